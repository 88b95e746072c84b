"""Simulated odometry, GNSS and localisation (nanuk_sim.odometry): each error term against its closed form
on synthetic motion, seeding, smoothness, GNSS statistics, the EKF against the truth; then the default
model on a real pybullet drive (drift a plausible share of the distance, localised pose within a few
sigma of the truth)."""
import math

import numpy as np
import pytest
from nav_geometry.angles import yaw_of_quaternion

from nanuk_sim import procedural as P
from nanuk_sim.odometry import (Gnss, GnssParams, Localiser, LocaliserParams, NavigationParams, Normals,
                                SimulatedNavigation, WheelOdometry, WheelOdometryParams, rotate_quat_about_z)
from nanuk_sim.vehicle import body_twist
from nanuk_sim.world import SimParams, Simulation

DT = 0.02   # odom tick, s (sim_node's 50 Hz)
ZERO = dict(scale_error_std=0.0, distance_noise_m_per_sqrt_m=0.0, slip_noise_ratio=0.0, gyro_scale_error_std=0.0,
            gyro_bias_std_deg_per_h=0.0, gyro_arw_deg_per_sqrt_h=0.0, yaw_scale_error_std=0.0,
            yaw_drift_std_deg_per_m=0.0, yaw_noise_rad_per_sqrt_rad=0.0, slip_yaw_noise_rad_per_m=0.0)


def quat(yaw):
    return (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))


def planar_drive(odo, v, omega, seconds, yaw0=0.0, slip=0.0):
    """Drive odo along the exact planar arc (v m/s, omega rad/s) from (0, 0, yaw0); returns the true end
    pose (x, y, yaw) and the odometry position after every tick."""
    x = y = 0.0
    yaw = yaw0
    track = []
    for _ in range(int(round(seconds / DT))):
        if abs(omega) > 1e-12:
            x += v / omega * (math.sin(yaw + omega * DT) - math.sin(yaw))
            y -= v / omega * (math.cos(yaw + omega * DT) - math.cos(yaw))
        else:
            x += v * DT * math.cos(yaw)
            y += v * DT * math.sin(yaw)
        yaw += omega * DT
        # the forward speed of the chord (the odometry integrates one straight step per tick)
        chord = v * DT * (math.sin(omega * DT / 2) / (omega * DT / 2) if abs(omega) > 1e-12 else 1.0)
        odo.step(DT, 0.165, quat(yaw), chord / DT, 0.0, chord / DT + slip)
        track.append((odo.x, odo.y))
    return (x, y, yaw), track


def odometry(seed=0, **kw):
    params = dict(ZERO)
    params.update(kw)
    odo = WheelOdometry(WheelOdometryParams(**params), Normals(np.random.default_rng(seed)))
    return odo


def start(odo, yaw0=0.0):
    odo.reset((0.0, 0.0, 0.165), quat(yaw0))
    return odo


def test_error_free_odometry_follows_the_arc():
    odo = start(odometry(), 0.4)
    (x, y, yaw), _ = planar_drive(odo, 0.8, 0.3, 20.0, yaw0=0.4)
    # per-tick chord with the heading of the tick's end: error O(omega dt) per tick along the arc
    assert math.hypot(odo.x - x, odo.y - y) < 0.05
    assert abs(odo.yaw - math.atan2(math.sin(yaw), math.cos(yaw))) < 1e-9
    assert odo.z == pytest.approx(0.165)


def test_scale_error_stretches_a_straight_line_by_exactly_the_drawn_factor():
    odo = start(odometry(seed=3, scale_error_std=0.02))
    assert odo.scale != 0.0
    planar_drive(odo, 1.0, 0.0, 10.0)
    assert odo.x == pytest.approx(10.0 * (1.0 + odo.scale), abs=1e-9)
    assert odo.y == pytest.approx(0.0, abs=1e-12)


def test_gyro_bias_turns_the_heading_by_bias_times_time():
    odo = start(odometry(seed=1, gyro_bias_std_deg_per_h=10.0))
    planar_drive(odo, 0.5, 0.0, 60.0)
    assert odo.yaw == pytest.approx(odo.gyro_bias * 60.0, rel=1e-6)
    assert abs(math.degrees(odo.gyro_bias) * 3600.0) < 50.0   # a 1-sigma 10 deg/h draw


def test_gyro_scale_error_is_per_radian_turned():
    odo = start(odometry(seed=2, gyro_scale_error_std=0.005))
    planar_drive(odo, 0.0, 1.0, 2 * math.pi)   # one full turn on the spot
    assert odo.turned == pytest.approx(2 * math.pi, abs=DT)
    assert odo.offset == pytest.approx(odo.turned * odo.gyro_scale, rel=1e-6)


def test_wheel_heading_drifts_per_metre_and_per_radian():
    per_m = start(odometry(seed=4, heading_source="wheels", yaw_drift_std_deg_per_m=0.15))
    planar_drive(per_m, 1.0, 0.0, 10.0)
    assert per_m.offset == pytest.approx(per_m.yaw_per_m * 10.0, rel=1e-6)
    per_rad = start(odometry(seed=5, heading_source="wheels", yaw_scale_error_std=0.05))
    planar_drive(per_rad, 0.0, 0.5, 4.0)
    assert per_rad.offset == pytest.approx(per_rad.yaw_scale * 2.0, rel=1e-6)
    # the gyro ignores the wheel-only terms
    gyro = start(odometry(seed=4, heading_source="gyro", yaw_drift_std_deg_per_m=0.15, yaw_scale_error_std=0.05))
    planar_drive(gyro, 1.0, 0.5, 10.0)
    assert gyro.offset == 0.0


def test_slip_noise_grows_with_slip():
    """Distance error spread over 40 seeds: without slip the random walk sigma sqrt(d) * k; with slip s
    it adds slip_noise_ratio * s * dt per tick (independent), compared with the closed form."""
    def spread(slip):
        errs = []
        for seed in range(40):
            odo = start(odometry(seed=seed, distance_noise_m_per_sqrt_m=0.005, slip_noise_ratio=0.3))
            planar_drive(odo, 1.0, 0.0, 10.0, slip=slip)
            errs.append(odo.x - 10.0)
        return float(np.std(errs))
    ticks = 10.0 / DT
    expect_dry = 0.005 * math.sqrt(10.0)
    expect_slip = math.sqrt(expect_dry ** 2 + ticks * (0.3 * 0.5 * DT) ** 2)
    assert spread(0.0) == pytest.approx(expect_dry, rel=0.35)
    assert spread(0.5) == pytest.approx(expect_slip, rel=0.35)
    assert spread(0.5) > 1.5 * spread(0.0)


def test_same_seed_same_odometry_and_smooth_steps():
    a = start(odometry(seed=7, **{**WheelOdometryParams().__dict__}))
    b = start(odometry(seed=7, **{**WheelOdometryParams().__dict__}))
    c = start(odometry(seed=8, **{**WheelOdometryParams().__dict__}))
    _, ta = planar_drive(a, 0.8, 0.2, 10.0, slip=0.2)
    _, tb = planar_drive(b, 0.8, 0.2, 10.0, slip=0.2)
    _, tc = planar_drive(c, 0.8, 0.2, 10.0, slip=0.2)
    assert ta == tb and ta != tc
    steps = np.hypot(*np.diff(np.array(ta), axis=0).T)
    assert steps.max() < 0.8 * DT * 1.5   # no jumps: every tick moves about v dt


def test_height_follows_the_truth_but_a_long_climb_measures_high():
    """Up a 10 % slope for 10 m of travel with a +2 % scale error: 1 m climbed, measured 1.02 m; a
    vertical drop (settling) with no travel is followed as it is."""
    pitch = -math.atan(0.1)   # nose up = negative pitch about y (REP-103)
    q = (0.0, math.sin(pitch / 2), 0.0, math.cos(pitch / 2))
    odo = odometry(scale_error_std=1.0)
    odo.reset((0.0, 0.0, 0.2), q)
    odo.scale = 0.02
    odo.step(DT, 0.15, q, 0.0, 0.0, 0.0)             # settles 5 cm without moving
    assert odo.z == pytest.approx(0.15)
    ds = 10.0 / 500
    z = 0.15
    for _ in range(500):
        z += ds * math.sin(-pitch)
        odo.step(DT, z, q, ds / DT, 0.0, ds / DT)
    assert z - 0.15 == pytest.approx(10.0 * math.sin(-pitch))
    assert odo.z - 0.15 == pytest.approx(1.02 * (z - 0.15), rel=1e-6)


def test_a_sideways_skid_down_a_cross_slope_is_seen_in_neither_position_nor_height():
    """Rolled 18 deg on a cross slope, the body slides 0.3 m along its own y axis (downhill) without wheel
    travel: the odometry's x, y and z all stay (scans placed with it stay consistent with the earlier ones);
    a drop along gravity without travel (settling) is still followed."""
    roll = math.radians(18.0)    # about x: the body's y axis rises by sin(roll) per metre
    q = (math.sin(roll / 2), 0.0, 0.0, math.cos(roll / 2))
    odo = odometry()
    odo.reset((0.0, 0.0, 0.2), q)
    v_side = -0.3 / 1.0           # body -y is downhill for this roll (its y axis rises by sin(roll))
    z = 0.2
    for _ in range(50):
        z += v_side * DT * math.sin(roll)
        odo.step(DT, z, q, 0.0, v_side, 0.0)
    assert z - 0.2 == pytest.approx(-0.3 * math.sin(roll))
    assert (odo.x, odo.y, odo.z) == pytest.approx((0.0, 0.0, 0.2), abs=1e-9)
    odo.step(DT, z - 0.05, q, 0.0, 0.0, 0.0)   # settles 5 cm without moving
    assert odo.z == pytest.approx(0.15)


def test_rotate_quat_about_z_keeps_roll_and_pitch():
    q = (0.1, -0.2, 0.3, math.sqrt(1 - 0.14))
    r = rotate_quat_about_z(q, 0.5)
    assert yaw_of_quaternion(*r) == pytest.approx(yaw_of_quaternion(*q) + 0.5)

    def z_axis(q):
        x, y, z, w = q
        return 2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y)
    zq, zr = z_axis(q), z_axis(r)
    assert zr[2] == pytest.approx(zq[2])   # tilt from vertical unchanged
    assert math.hypot(*zr[:2]) == pytest.approx(math.hypot(*zq[:2]))


def test_gnss_errors_have_the_set_spread_and_correlation():
    p = GnssParams(rate_hz=5.0, white_sigma_m=0.25, bias_sigma_m=0.25, bias_time_s=100.0)
    first, lag1 = [], []
    for seed in range(200):
        g = Gnss(p, Normals(np.random.default_rng(seed)))
        g.reset()
        e = [g.fix(0.0, 0.0, 0.2)[0] for _ in range(2)]
        first.append(e[0])
        lag1.append(e[1])
    first, lag1 = np.array(first), np.array(lag1)
    assert np.std(first) == pytest.approx(p.sigma_m, rel=0.15)
    # successive fixes share the bias: correlation bias^2 / (bias^2 + white^2) = 0.5
    assert np.corrcoef(first, lag1)[0, 1] == pytest.approx(0.5, abs=0.15)


def test_localiser_recovers_the_heading_error_of_odometry_from_fixes():
    """Odometry 3 deg off in heading, exact GNSS: after 20 m the EKF's map pose is on the truth and
    map -> odom holds the 3 deg."""
    loc = Localiser(LocaliserParams(init_yaw_sigma_deg=5.0), fix_sigma_m=0.05)
    err = math.radians(3.0)
    loc.reset((0.0, 0.0), 0.0, (0.0, 0.0, err))
    for k in range(1, 101):   # 5 Hz, 1 m/s along x in truth; odometry along its rotated heading
        d = 0.2 * k
        loc.predict((d * math.cos(err), d * math.sin(err), err), 0.2)
        loc.update((d, 0.0))
    assert abs(loc.x[0] - 20.0) < 0.05 and abs(loc.x[1]) < 0.05
    assert abs(loc.x[2]) < math.radians(0.3)
    assert loc.map_to_odom((20 * math.cos(err), 20 * math.sin(err), err))[2] == pytest.approx(-err, abs=math.radians(0.3))


def test_bad_parameters_name_the_problem():
    with pytest.raises(ValueError, match="heading_source"):
        WheelOdometryParams(heading_source="compass").validate()
    with pytest.raises(ValueError, match="scale_error_std"):
        WheelOdometryParams(scale_error_std=-0.1).validate()
    with pytest.raises(ValueError, match="rate_hz"):
        GnssParams(rate_hz=0.0).validate()


def drive_real(nav_params, seed, sim):
    """Drive a known path on flat ground with real pybullet: 12 s straight at 0.8 m/s, a 10 s left arc
    (0.3 rad/s), 10 s straight; ticks the navigation at 50 Hz; returns (nav, odometry error m, max
    localisation error m, distance m, the true sideways skid: the integral of the body's sideways
    velocity in map, m)."""
    sim.load(P.generate("flat", 0), (0.0, 0.0, 0.0), (40.0, 0.0), seed)
    nav = SimulatedNavigation(nav_params)
    nav.reset(seed, sim.time, *sim.pose())
    loc_err = 0.0
    skid = np.zeros(2)
    steps = int(32.0 / sim.dt)
    for i in range(steps):
        t = i * sim.dt
        if i % 10 == 0:
            sim.set_command(0.8, 0.3 if 12.0 <= t < 22.0 else 0.0)
        sim.step()
        if i % 2 == 1:
            pos, q = sim.pose()
            lin, _ = sim.twist_body()
            yaw = yaw_of_quaternion(*q)
            skid += 2 * sim.dt * lin[1] * np.array([-math.sin(yaw), math.cos(yaw)])
            nav.tick(sim.time, pos, q, lin, body_twist(*sim.rates, sim.p.vehicle)[0])
            mx, my, _ = nav.map_pose()
            loc_err = max(loc_err, math.hypot(mx - pos[0], my - pos[1]))
    pos, _ = sim.pose()
    return nav, math.hypot(nav.odom.x - pos[0], nav.odom.y - pos[1]), loc_err, nav.odom.distance, float(np.hypot(*skid))


@pytest.fixture(scope="module")
def flat_sim():
    sim = Simulation(SimParams())
    yield sim
    sim.close()


def test_default_model_on_a_real_drive_drifts_plausibly_and_localises(flat_sim):
    params = NavigationParams()
    ratios = []
    for seed in range(4):
        nav, odo_err, loc_err, dist, _ = drive_real(params, seed, flat_sim)
        assert dist > 20.0
        ratios.append(odo_err / dist)
        # localised within 4 sigma of the receiver (radial: P(> 4 sigma) = exp(-8) per sample)
        assert loc_err < 4.0 * params.gnss.sigma_m, f"seed {seed}: localisation {loc_err:.2f} m off"
        assert nav.fixes == pytest.approx(32.0 * params.gnss.rate_hz, abs=2)
    rms = math.sqrt(sum(r * r for r in ratios) / len(ratios))
    assert 0.005 < rms < 0.05, f"odometry drift {[f'{100 * r:.2f} %' for r in ratios]} of the distance"


def test_error_free_model_on_a_real_drive_equals_the_truth(flat_sim):
    """The limit of no error (what ~odometry perfect publishes): odometry and localisation on the truth,
    up to the sideways skid the odometry does not see (integrated from the true sideways velocity)."""
    params = NavigationParams(odometry=WheelOdometryParams(**ZERO),
                              gnss=GnssParams(white_sigma_m=1e-4, bias_sigma_m=1e-4),
                              localiser=LocaliserParams(init_yaw_sigma_deg=0.0))
    _, odo_err, loc_err, dist, skid = drive_real(params, 0, flat_sim)
    assert skid > 0.05                                  # Bullet's skid-steer does skid sideways in the arc
    assert odo_err == pytest.approx(skid, abs=0.02)     # ... and that is all the error-free odometry misses
    assert loc_err < 0.03   # between fixes (0.2 s) the unseen skid (< 0.1 m/s in Bullet's arc) accumulates
