"""Simulated wheel odometry, GNSS fixes and the localisation filter that gives map -> odom (ROS-free).

On a robot the controller never sees the true pose: `odom -> base_link` comes from wheel odometry
(smooth, drifting) and `map -> odom` from a localisation that corrects the drift at each GNSS fix (so
it jumps a little). sim_node publishes these (`~odometry realistic`); `ground_truth/odom` stays for the
recorder and the metrics only.

WheelOdometry: the true body motion of each odom tick plus errors, integrated like a robot's odometry:
  - distance: the body's forward displacement (base_link x; wheel odometry cannot see sideways skid)
    times (1 + scale error), the scale error drawn once per trial (tyre radius, load, terrain); plus a
    random walk and a noise proportional to the wheel slip (wheel-rate speed vs body speed, and the
    body's sideways speed): odometry gets worse where the wheels slip.
  - heading (`heading_source`): `gyro` (default) integrates a MEMS yaw-rate gyro: scale error, a bias
    drawn once per trial (residual after the standstill calibration), angle random walk. `wheels`
    integrates the wheels' yaw: error per radian turned (the skid-steer effective track factor is
    terrain dependent, Mandow et al. 2007), drift per metre (unequal effective wheel radii, Borenstein
    and Feng 1996), and noise growing with the turn and with slip.
  - roll and pitch come from the IMU's gravity reference and are taken as true (their error is not
    modelled); z is the true height change plus the distance error along the climb (the settling at the
    spawn and the bounce of the suspension are not wheel travel; a climb measured too long is too high),
    less the height the body's sideways skid changed: the odometry sees that skid neither in x, y nor z
    (a skid-steer turning on a cross slope slides downhill; with z following it and x, y not, every scan
    was placed lower than the last by the slope times the slide, and a planar slope read as holes).
Gnss: a fix of the true horizontal position at `rate_hz` with white noise plus a first-order
Gauss-Markov bias (GNSS errors are correlated over tens of seconds: multipath, atmosphere). Outages (no
fix) and multipath episodes (biased fixes) on top of it: nanuk_sim.gnss (off by default; `preset outage`).
Localiser: the smallest honest filter (robot_localization is not in Debian): a 3-state EKF on the
vehicle's map pose (x, y, yaw), predicted at each fix with the odometry increment since the previous
fix and updated with the fix; map -> odom = map pose (+) inverse(odom pose). Yaw is observed only
through the track (single antenna, no heading). It treats the fixes as independent, so with a GNSS bias
it is overconfident and the localised pose carries the bias: as on a robot with that receiver. Without a
fix (an outage) it dead-reckons on the odometry and its covariance grows. An optional Mahalanobis gate
(`gate_chi2`, off by default) rejects a fix whose innovation nu = fix - predicted position has
nu' S^-1 nu > gate_chi2, with S = H P H' + R + (gate_scale_std * D)^2 I, D the odometry distance since the
last accepted fix (the odometry scale error, which the 3-state filter does not model, over what it
dead-reckoned); after gate_max_rejected_s of rejecting every fix it takes the next one, with its
innovation added to the position covariance (the filter, not the fixes, is then taken to be wrong).

Everything is seeded from the trial seed (numpy Generator) and deterministic for it. The per-tick cost is
scalar arithmetic (no numpy array maths at the odom rate); the EKF runs at the fix rate.
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import numpy as np
from nav_geometry.angles import yaw_of_quaternion

from .gnss import Degradations, apply_preset

LOG = logging.getLogger(__name__)

ODOMETRY_STREAM = 0x0D0   # seed-sequence stream of the odometry / GNSS noise (LiDAR noise uses the plain seed)
HEADING_SOURCES = ("gyro", "wheels")
DEG = math.pi / 180.0
HOUR = 3600.0


@dataclass
class WheelOdometryParams:
    """Error model of the robot's odometry. *_std fields are drawn once per trial (1 sigma)."""

    heading_source: str = "gyro"              # gyro | wheels: what integrates the heading
    scale_error_std: float = 0.02             # distance scale error, fraction (1 sigma, per trial)
    distance_noise_m_per_sqrt_m: float = 0.005  # random-walk distance noise, m per sqrt(m travelled)
    slip_noise_ratio: float = 0.3             # distance noise per metre of wheel slip, m/m (1 sigma)
    gyro_scale_error_std: float = 0.005       # gyro scale error, fraction (1 sigma, per trial)
    gyro_bias_std_deg_per_h: float = 10.0     # gyro bias left after calibration, deg/h (1 sigma, per trial)
    gyro_arw_deg_per_sqrt_h: float = 0.3      # gyro angle random walk, deg per sqrt(h)
    yaw_scale_error_std: float = 0.05         # wheels: yaw error per radian turned, fraction (1 sigma, per trial)
    yaw_drift_std_deg_per_m: float = 0.15     # wheels: heading drift per metre, deg/m (1 sigma, per trial)
    yaw_noise_rad_per_sqrt_rad: float = 0.02  # wheels: yaw random walk, rad per sqrt(rad turned)
    slip_yaw_noise_rad_per_m: float = 0.05    # wheels: yaw noise per metre of wheel slip, rad/m (1 sigma)

    def validate(self) -> None:
        if self.heading_source not in HEADING_SOURCES:
            raise ValueError(f"wheel_odometry/heading_source must be one of {HEADING_SOURCES}, "
                             f"got {self.heading_source!r}")
        negative = [k for k, v in vars(self).items() if isinstance(v, float) and v < 0]
        if negative:
            raise ValueError(f"wheel_odometry parameters must be >= 0: {', '.join(negative)}")


@dataclass
class GnssParams:
    """GNSS receiver: horizontal fixes of the antenna (at base_link) in map."""

    rate_hz: float = 5.0            # fix rate, Hz (sim time)
    white_sigma_m: float = 0.25     # independent noise of each fix, per axis, m (1 sigma)
    bias_sigma_m: float = 0.25      # slowly varying error common to successive fixes, per axis, m (1 sigma)
    bias_time_s: float = 100.0      # correlation time of that error (first-order Gauss-Markov), s
    # Degradations (nanuk_sim.gnss; all 0 = none, the default). preset: '' or a name of gnss.GNSS_PRESETS.
    preset: str = ""
    outage_first_m: float = 0.0     # distance schedule: first outage after this distance driven, m
    outage_every_m: float = 0.0     # ... then one every this distance, m (0 = no distance schedule)
    outage_first_s: float = 0.0     # time schedule: first outage this long after the start, s (sim)
    outage_every_s: float = 0.0     # ... then one every this long, s (0 = no time schedule)
    outage_length_s: float = 60.0   # length of each scheduled outage, s (sim)
    random_outage_rate_per_h: float = 0.0   # random outages, Poisson, per hour of sim time (0 = none)
    random_outage_min_s: float = 5.0        # their length, uniform in [min, max], s
    random_outage_max_s: float = 30.0
    multipath_rate_per_h: float = 0.0       # multipath episodes, Poisson, per hour of sim time (0 = none)
    multipath_bias_m: float = 3.0           # bias of every fix in an episode (random direction), m
    multipath_min_s: float = 2.0            # episode length, uniform in [min, max], s
    multipath_max_s: float = 8.0

    def validate(self) -> None:
        if self.rate_hz <= 0 or self.bias_time_s <= 0:
            raise ValueError(f"gnss/rate_hz and gnss/bias_time_s must be > 0, got {self.rate_hz}, {self.bias_time_s}")
        if self.white_sigma_m < 0 or self.bias_sigma_m < 0:
            raise ValueError("gnss/white_sigma_m and gnss/bias_sigma_m must be >= 0 m")
        negative = [k for k, v in vars(self).items() if isinstance(v, float) and v < 0]
        if negative:
            raise ValueError(f"gnss parameters must be >= 0: {', '.join(negative)}")
        if (self.outage_every_m > 0 or self.outage_every_s > 0) and self.outage_length_s <= 0:
            raise ValueError("gnss/outage_length_s must be > 0 s when an outage schedule is set")
        for lo, hi in (("random_outage_min_s", "random_outage_max_s"), ("multipath_min_s", "multipath_max_s")):
            if getattr(self, lo) > getattr(self, hi):
                raise ValueError(f"gnss/{lo} ({getattr(self, lo)}) must be <= gnss/{hi} ({getattr(self, hi)})")

    @property
    def sigma_m(self) -> float:
        """Total per-axis 1 sigma of a fix (what a receiver reports as its accuracy), m."""
        return math.hypot(self.white_sigma_m, self.bias_sigma_m)


@dataclass
class LocaliserParams:
    """The EKF's own tuning (the robot's belief about its sensors, not the truth of the model)."""

    fix_sigma_m: float = 0.0                  # per-axis 1 sigma of a fix, m; 0 = the receiver's (GnssParams.sigma_m)
    along_m_per_sqrt_m: float = 0.03          # odometry distance uncertainty, m per sqrt(m travelled)
    lateral_m_per_sqrt_m: float = 0.02        # odometry sideways uncertainty, m per sqrt(m travelled)
    yaw_rad_per_sqrt_m: float = 0.003         # odometry heading uncertainty per distance, rad per sqrt(m)
    yaw_rad_per_sqrt_rad: float = 0.01        # ... per angle turned, rad per sqrt(rad)
    xy_m_per_sqrt_s: float = 0.005            # standstill: position uncertainty growth, m per sqrt(s)
    init_yaw_sigma_deg: float = 1.0           # initial heading error (start heading known to this), deg (1 sigma)
    gate_chi2: float = 0.0                    # Mahalanobis gate on the fix innovation, chi-square 2 dof (0 = off;
                                              # 13.8 = 99.9 %, 9.21 = 99 %)
    gate_scale_std: float = 0.03              # gate: odometry scale error allowed over the distance dead-reckoned
                                              # since the last accepted fix, fraction (1 sigma)
    gate_max_rejected_s: float = 15.0         # gate: after rejecting every fix this long, take the next one, s

    def validate(self) -> None:
        negative = [k for k, v in vars(self).items() if v < 0]
        if negative:
            raise ValueError(f"localisation parameters must be >= 0: {', '.join(negative)}")


@dataclass
class NavigationParams:
    odometry: WheelOdometryParams = field(default_factory=WheelOdometryParams)
    gnss: GnssParams = field(default_factory=GnssParams)
    localiser: LocaliserParams = field(default_factory=LocaliserParams)

    def validate(self) -> None:
        self.odometry.validate()
        self.gnss.validate()
        self.localiser.validate()


class Normals:
    """Standard normal draws from a numpy Generator, fetched in blocks (one scalar draw costs ~1 us)."""

    def __init__(self, rng: np.random.Generator, block: int = 4096) -> None:
        self.rng, self.block = rng, block
        self.buf: list[float] = []
        self.i = 0

    def __call__(self) -> float:
        if self.i >= len(self.buf):
            self.buf, self.i = self.rng.standard_normal(self.block).tolist(), 0
        self.i += 1
        return self.buf[self.i - 1]


def diagonal_6x6(diag) -> tuple[float, ...]:
    """Row-major 6x6 matrix (36 floats) with `diag` on its diagonal (element i at 7 * i), zeros elsewhere."""
    out = [0.0] * 36
    out[0::7] = diag
    return tuple(out)


def wrap(a: float) -> float:
    """Angle in (-pi, pi], rad."""
    return math.atan2(math.sin(a), math.cos(a))


def rotate_quat_about_z(q, angle: float) -> tuple[float, float, float, float]:
    """Quaternion (x, y, z, w) of Rz(angle) * R(q): same roll and pitch w.r.t. gravity, yaw + angle."""
    x, y, z, w = q
    s, c = math.sin(angle / 2), math.cos(angle / 2)
    return c * x - s * y, c * y + s * x, c * z + s * w, c * w - s * z


class WheelOdometry:
    """Integrates the true body motion plus the error model; step() once per odom tick."""

    def __init__(self, p: WheelOdometryParams, normals: Normals) -> None:
        p.validate()
        self.p, self.n = p, normals

    def reset(self, pos, quat) -> None:
        """Start at the true pose (position m, quaternion xyzw); draw this trial's systematic errors."""
        p, n = self.p, self.n
        self.scale = p.scale_error_std * n()
        self.gyro_scale = p.gyro_scale_error_std * n()
        self.gyro_bias = p.gyro_bias_std_deg_per_h * DEG / HOUR * n()       # rad/s
        self.yaw_scale = p.yaw_scale_error_std * n()
        self.yaw_per_m = p.yaw_drift_std_deg_per_m * DEG * n()               # rad/m
        self.x, self.y, self.z = (float(v) for v in pos)
        self.true_z = self.z
        self.true_yaw = yaw_of_quaternion(*quat)
        self.offset = 0.0          # odometry heading - true heading, rad
        self.quat = tuple(float(v) for v in quat)
        self.v = self.omega = 0.0  # last measured forward speed (m/s) and yaw rate (rad/s)
        self.distance = self.turned = self.elapsed = 0.0   # |m| travelled, |rad| turned, s
        self.slip_var_s = self.slip_var_yaw = 0.0          # accumulated slip noise variances, m^2, rad^2
        self.slip = 0.0

    def step(self, dt: float, z: float, quat, v_forward: float, v_sideways: float, v_wheels: float) -> None:
        """Advance by dt s: true height (m) and orientation (xyzw) now, true body forward and sideways
        speeds (m/s), the speed the wheel rates would give (m/s, for the slip)."""
        if dt <= 0:
            return
        dz, self.true_z = z - self.true_z, z
        p, n = self.p, self.n
        yaw = yaw_of_quaternion(*quat)
        dyaw = wrap(yaw - self.true_yaw)
        self.true_yaw = yaw
        ds = v_forward * dt
        self.slip = abs(v_wheels - v_forward) + abs(v_sideways)           # m/s
        slip_sd = p.slip_noise_ratio * self.slip * dt
        self.slip_var_s += slip_sd * slip_sd
        ds_odo = ds * (1.0 + self.scale) + n() * math.sqrt(p.distance_noise_m_per_sqrt_m ** 2 * abs(ds)
                                                           + slip_sd * slip_sd)
        self.offset += self._heading_error(dt, dyaw, ds)
        # the body's forward axis (true roll / pitch) turned by the heading error; its sideways axis's rise
        x, y, z, w = quat
        fx, fy, fz = 1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w)
        side_z = 2 * (y * z + x * w)
        c, s = math.cos(self.offset), math.sin(self.offset)
        self.x += (c * fx - s * fy) * ds_odo
        self.y += (s * fx + c * fy) * ds_odo
        self.z += dz + fz * (ds_odo - ds) - side_z * v_sideways * dt
        self.quat = rotate_quat_about_z(quat, self.offset)
        self.v = ds_odo / dt
        self.distance += abs(ds)
        self.turned += abs(dyaw)
        self.elapsed += dt

    def _heading_error(self, dt: float, dyaw: float, ds: float) -> float:
        """Error (rad) of the measured heading change over this tick: measured - true."""
        p, n = self.p, self.n
        if p.heading_source == "gyro":
            arw = p.gyro_arw_deg_per_sqrt_h * DEG / math.sqrt(HOUR)       # rad / sqrt(s)
            err = dyaw * self.gyro_scale + self.gyro_bias * dt + arw * math.sqrt(dt) * n()
        else:
            slip_sd = p.slip_yaw_noise_rad_per_m * self.slip * dt
            self.slip_var_yaw += slip_sd * slip_sd
            err = (dyaw * self.yaw_scale + self.yaw_per_m * abs(ds)
                   + n() * math.sqrt(p.yaw_noise_rad_per_sqrt_rad ** 2 * abs(dyaw) + slip_sd * slip_sd))
        self.omega = (dyaw + err) / dt
        return err

    @property
    def yaw(self) -> float:
        return wrap(self.true_yaw + self.offset)

    def sigmas(self) -> tuple[float, float]:
        """Model 1 sigma of the accumulated (along-track position m, heading rad) error since reset."""
        p = self.p
        s_along = math.sqrt((p.scale_error_std * self.distance) ** 2
                            + p.distance_noise_m_per_sqrt_m ** 2 * self.distance + self.slip_var_s)
        if p.heading_source == "gyro":
            arw = p.gyro_arw_deg_per_sqrt_h * DEG / math.sqrt(HOUR)
            s_yaw = math.sqrt((p.gyro_scale_error_std * self.turned) ** 2 + arw * arw * self.elapsed
                              + (p.gyro_bias_std_deg_per_h * DEG / HOUR * self.elapsed) ** 2)
        else:
            s_yaw = math.sqrt((p.yaw_scale_error_std * self.turned) ** 2
                              + (p.yaw_drift_std_deg_per_m * DEG * self.distance) ** 2
                              + p.yaw_noise_rad_per_sqrt_rad ** 2 * self.turned + self.slip_var_yaw)
        return s_along, s_yaw

    def pose_covariance(self) -> tuple[float, ...]:
        """Row-major 6x6 (x, y, z, roll, pitch, yaw) covariance of the odom pose: the model's 1 sigma,
        with the sideways error of a heading error of half the final one over the distance travelled."""
        s_along, s_yaw = self.sigmas()
        var_xy = s_along ** 2 + (0.5 * s_yaw * self.distance) ** 2 + 1e-6
        diag = (var_xy, var_xy, var_xy, 1e-4, 1e-4, s_yaw ** 2 + 1e-6)   # roll/pitch: IMU, ~0.6 deg
        return diagonal_6x6(diag)

    def twist_covariance(self, dt: float) -> tuple[float, ...]:
        """Row-major 6x6 covariance of the reported twist (forward and yaw rate) over a tick of dt s."""
        p = self.p
        v = abs(self.v)
        var_v = ((p.scale_error_std * v) ** 2 + p.distance_noise_m_per_sqrt_m ** 2 * v / dt
                 + (p.slip_noise_ratio * self.slip) ** 2 + 1e-6)
        if p.heading_source == "gyro":
            arw = p.gyro_arw_deg_per_sqrt_h * DEG / math.sqrt(HOUR)
            var_w = ((p.gyro_scale_error_std * self.omega) ** 2 + arw * arw / dt
                     + (p.gyro_bias_std_deg_per_h * DEG / HOUR) ** 2)
        else:
            var_w = ((p.yaw_scale_error_std * self.omega) ** 2 + (p.yaw_drift_std_deg_per_m * DEG * v) ** 2
                     + p.yaw_noise_rad_per_sqrt_rad ** 2 * abs(self.omega) / dt
                     + (p.slip_yaw_noise_rad_per_m * self.slip) ** 2)
        diag = (var_v, 1e-6, 1e-6, 1e-6, 1e-6, var_w + 1e-6)
        return diagonal_6x6(diag)


class Gnss:
    """Fixes of the true horizontal position: truth + Gauss-Markov bias + white noise."""

    def __init__(self, p: GnssParams, normals: Normals) -> None:
        p.validate()
        self.p, self.n = p, normals

    def reset(self) -> None:
        self.bias = [self.p.bias_sigma_m * self.n(), self.p.bias_sigma_m * self.n()]

    def fix(self, x: float, y: float, dt: float) -> tuple[float, float]:
        """A fix (m, map) of the true position (x, y) m, dt s after the previous one."""
        p, n = self.p, self.n
        a = math.exp(-dt / p.bias_time_s)
        q = p.bias_sigma_m * math.sqrt(max(0.0, 1.0 - a * a))
        self.bias = [a * b + q * n() for b in self.bias]
        return x + self.bias[0] + p.white_sigma_m * n(), y + self.bias[1] + p.white_sigma_m * n()


class Localiser:
    """EKF on the map pose (x m, y m, yaw rad): predict with odometry increments, update with fixes."""

    def __init__(self, p: LocaliserParams, fix_sigma_m: float) -> None:
        p.validate()
        self.p = p
        self.r = (p.fix_sigma_m or fix_sigma_m) ** 2

    def reset(self, fix: tuple[float, float], yaw: float, odom_pose: tuple[float, float, float]) -> None:
        """Initial map pose: position from the first fix, heading `yaw` (rad, known to init_yaw_sigma)."""
        self.x = np.array([fix[0], fix[1], yaw])
        self.P = np.diag([self.r, self.r, (self.p.init_yaw_sigma_deg * DEG) ** 2])
        self.last_odom = odom_pose
        self.dr_m = 0.0             # odometry distance since the last accepted fix, m
        self.rejecting_s = 0.0      # time since the first of the fixes rejected in a row, s (0: none rejected)
        self.rejected = self.reacquired = 0
        self.d2 = 0.0               # squared Mahalanobis distance of the last fix's innovation (gate on)

    def predict(self, odom_pose: tuple[float, float, float], dt: float) -> None:
        """Move the map pose by the odometry increment since the last call (odom poses x, y, yaw)."""
        p = self.p
        x0, y0, t0 = self.last_odom
        x1, y1, t1 = odom_pose
        c0, s0 = math.cos(t0), math.sin(t0)
        dx, dy = c0 * (x1 - x0) + s0 * (y1 - y0), -s0 * (x1 - x0) + c0 * (y1 - y0)   # in the old body frame
        dth = wrap(t1 - t0)
        self.last_odom = odom_pose
        th = self.x[2]
        c, s = math.cos(th), math.sin(th)
        self.x = self.x + np.array([c * dx - s * dy, s * dx + c * dy, dth])
        self.x[2] = wrap(self.x[2])
        F = np.array([[1.0, 0.0, -s * dx - c * dy], [0.0, 1.0, c * dx - s * dy], [0.0, 0.0, 1.0]])
        d = math.hypot(dx, dy)
        G = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])   # body -> map
        stand = p.xy_m_per_sqrt_s ** 2 * dt
        Q = np.diag([p.along_m_per_sqrt_m ** 2 * d + stand, p.lateral_m_per_sqrt_m ** 2 * d + stand,
                     p.yaw_rad_per_sqrt_m ** 2 * d + p.yaw_rad_per_sqrt_rad ** 2 * abs(dth) + 1e-9 * dt])
        self.P = F @ self.P @ F.T + G @ Q @ G.T
        self.dr_m += d
        if self.rejecting_s > 0:
            self.rejecting_s += dt

    def update(self, fix: tuple[float, float]) -> bool:
        """Update with a fix (m, map); False when the gate rejected it (the state is then unchanged)."""
        H = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
        S = H @ self.P @ H.T + self.r * np.eye(2)
        nu = np.array(fix) - self.x[:2]
        p = self.p
        if p.gate_chi2 > 0:
            S_gate = S + (p.gate_scale_std * self.dr_m) ** 2 * np.eye(2)
            self.d2 = float(nu @ np.linalg.solve(S_gate, nu))
            if self.d2 > p.gate_chi2:
                if self.rejecting_s < p.gate_max_rejected_s:
                    self.rejected += 1
                    self.rejecting_s = max(self.rejecting_s, 1e-9)
                    return False
                LOG.info("localiser: %.1f s of rejected fixes; taking this one (innovation %.2f m)",
                         self.rejecting_s, float(np.hypot(*nu)))
                self.P[:2, :2] += np.outer(nu, nu)
                S = H @ self.P @ H.T + self.r * np.eye(2)
                self.reacquired += 1
        K = self.P @ H.T @ np.linalg.inv(S)
        self.x = self.x + K @ nu
        self.x[2] = wrap(self.x[2])
        self.P = (np.eye(3) - K @ H) @ self.P
        self.dr_m = self.rejecting_s = 0.0
        return True

    def position_sigma_m(self) -> float:
        """Radial 1 sigma of the position estimate, sqrt(var x + var y), m."""
        return math.sqrt(float(self.P[0, 0] + self.P[1, 1]))

    def map_to_odom(self, odom_pose: tuple[float, float, float]) -> tuple[float, float, float]:
        """map -> odom (x m, y m, yaw rad) that puts odom_pose at the estimated map pose."""
        xo, yo, to = odom_pose
        yaw = wrap(self.x[2] - to)
        c, s = math.cos(yaw), math.sin(yaw)
        return float(self.x[0] - (c * xo - s * yo)), float(self.x[1] - (s * xo + c * yo)), yaw


class SimulatedNavigation:
    """Wheel odometry + GNSS + localiser for one vehicle; tick() at the odom rate with the true state."""

    def __init__(self, p: NavigationParams) -> None:
        p.validate()
        gnss, localiser = apply_preset(p.gnss.preset, p.gnss, p.localiser)
        self.p = NavigationParams(odometry=p.odometry, gnss=gnss, localiser=localiser)
        self.p.validate()

    def reset(self, seed: int, t: float, pos, quat) -> None:
        """New trial at sim time t (s), the vehicle at its true pose (position m, quaternion xyzw)."""
        self.normals = Normals(np.random.default_rng([int(seed), ODOMETRY_STREAM]))
        self.odom = WheelOdometry(self.p.odometry, self.normals)
        self.gnss = Gnss(self.p.gnss, self.normals)
        self.loc = Localiser(self.p.localiser, self.p.gnss.sigma_m)
        self.odom.reset(pos, quat)
        self.gnss.reset()
        first = self.gnss.fix(float(pos[0]), float(pos[1]), 1.0 / self.p.gnss.rate_hz)
        yaw0 = self.odom.yaw + self.p.localiser.init_yaw_sigma_deg * DEG * self.normals()
        self.loc.reset(first, yaw0, self.odom_pose2d())
        self.t = self.t_fix = t
        self.next_fix = t + 1.0 / self.p.gnss.rate_hz
        self.tf = self.loc.map_to_odom(self.odom_pose2d())
        self.fixes = 1
        self.slots = 0                 # fix slots since the start (a fix, or none in an outage)
        self.fix: tuple[float, float] | None = first   # the last slot's fix (m, map); None: no fix (outage)
        self.degradations = Degradations(self.p.gnss, seed, t)
        self.truth_distance = 0.0      # true horizontal path length since the start, m (the outage schedule)
        self.last_xy = (float(pos[0]), float(pos[1]))

    def odom_pose2d(self) -> tuple[float, float, float]:
        return self.odom.x, self.odom.y, self.odom.yaw

    def tick(self, t: float, pos, quat, lin_body, v_wheels: float) -> bool:
        """Advance to sim time t (s) with the true base_link position (m), quaternion (xyzw), body-frame
        linear velocity (m/s) and the speed of the wheel rates (m/s). True when a fix updated map -> odom."""
        dt = t - self.t
        self.t = t
        self.odom.step(dt, float(pos[2]), quat, float(lin_body[0]), float(lin_body[1]), v_wheels)
        x, y = float(pos[0]), float(pos[1])
        self.truth_distance += math.hypot(x - self.last_xy[0], y - self.last_xy[1])
        self.last_xy = (x, y)
        if t + 1e-9 < self.next_fix:
            return False
        self.next_fix += 1.0 / self.p.gnss.rate_hz
        pose = self.odom_pose2d()
        self.loc.predict(pose, t - self.t_fix)
        fix = self.gnss.fix(x, y, t - self.t_fix)   # computed in an outage too: the same noise draws follow
        self.t_fix = t
        self.slots += 1
        deg = self.degradations
        deg.step(t, self.truth_distance)
        updated = False
        if deg.in_outage(t):
            self.fix = None
        else:
            bx, by = deg.multipath(t)
            if bx or by:
                fix = (fix[0] + bx, fix[1] + by)
            self.fix = fix
            updated = self.loc.update(fix)
            self.fixes += 1
        self.tf = self.loc.map_to_odom(pose)
        return updated

    def in_outage(self) -> bool:
        """Whether the receiver has no fix now (the last slot was in an outage)."""
        return self.fix is None

    def map_pose(self) -> tuple[float, float, float]:
        """The localised base_link pose in map (x m, y m, yaw rad): map -> odom applied to odom."""
        tx, ty, tyaw = self.tf
        c, s = math.cos(tyaw), math.sin(tyaw)
        x, y, yaw = self.odom_pose2d()
        return tx + c * x - s * y, ty + s * x + c * y, wrap(tyaw + yaw)
