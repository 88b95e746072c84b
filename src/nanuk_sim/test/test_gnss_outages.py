"""GNSS outages and multipath (nanuk_sim.gnss) and the localiser's dead reckoning and Mahalanobis gate
(nanuk_sim.odometry): the outage schedule by distance and by time against the slots it must blank, random
outages and multipath against their rates, the gate's rejection of biased fixes (and what happens without
it), the dead-reckoning drift of an outage against the closed form of the odometry model, the growth and
the recovery of the covariance, and the default fix stream byte-identical to the one before these existed."""
import dataclasses
import hashlib
import json
import math

import numpy as np
import pytest

from nanuk_sim.gnss import GNSS_PRESETS, Degradations, apply_preset, outage_model
from nanuk_sim.odometry import (Gnss, GnssParams, LocaliserParams, NavigationParams, Normals, SimulatedNavigation,
                                WheelOdometryParams)

DT = 0.02   # odom tick, s (sim_node's 50 Hz)
ZERO_ODOMETRY = dict(scale_error_std=0.0, distance_noise_m_per_sqrt_m=0.0, slip_noise_ratio=0.0,
                     gyro_scale_error_std=0.0, gyro_bias_std_deg_per_h=0.0, gyro_arw_deg_per_sqrt_h=0.0)
EXACT_GNSS = dict(white_sigma_m=0.01, bias_sigma_m=0.0)


def quat(yaw):
    return (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))


def drive(nav, seconds, v=1.0, omega_at=lambda t: 0.0, seed=0, every_slot=None):
    """Drive the planar arc (v m/s, omega_at(t) rad/s) from the origin along x at 50 Hz; at every fix slot
    call every_slot(t, true x, y, nav). Returns the true end (x, y, yaw)."""
    x = y = yaw = 0.0
    nav.reset(seed, 0.0, (0.0, 0.0, 0.165), quat(0.0))
    slots = nav.slots
    for i in range(1, int(round(seconds / DT)) + 1):
        t = i * DT
        w = omega_at(t)
        x += v * DT * math.cos(yaw)
        y += v * DT * math.sin(yaw)
        yaw += w * DT
        nav.tick(t, (x, y, 0.165), quat(yaw), (v, 0.0, 0.0), v)
        if nav.slots != slots and every_slot is not None:
            every_slot(t, x, y, nav)
        slots = nav.slots
    return x, y, yaw


def loc_error(nav, x, y):
    mx, my, _ = nav.map_pose()
    return math.hypot(mx - x, my - y)


def nav_with(odometry=None, localiser=None, **gnss):
    return SimulatedNavigation(NavigationParams(odometry=WheelOdometryParams(**(odometry or {})),
                                                gnss=GnssParams(**gnss), localiser=LocaliserParams(**(localiser or {}))))


# ---- the default is what it was ------------------------------------------------------------------------------

def reference_drive(seed):
    """The scripted drive whose default-model output was hashed before outages and multipath existed."""
    nav = SimulatedNavigation(NavigationParams())
    x = y = yaw = 0.0
    nav.reset(seed, 0.0, (0.0, 0.0, 0.165), quat(0.0))
    out = []
    for i in range(1, 3001):
        v, w = 0.8, (0.2 if 1000 <= i < 1500 else 0.0)
        x += v * DT * math.cos(yaw)
        y += v * DT * math.sin(yaw)
        yaw += w * DT
        if nav.tick(i * DT, (x, y, 0.165), quat(yaw), (v, 0.0, 0.0), v):
            out.append([*nav.tf, *nav.loc.x.tolist()])
    return out


def reference_fixes(seed):
    g = Gnss(GnssParams(), Normals(np.random.default_rng([seed, 0x0D0])))
    g.reset()
    return [list(g.fix(0.1 * k, -0.05 * k, 0.2)) for k in range(300)]


# sha256 of json.dumps of the lists above, computed with nanuk_sim.odometry at 1b91fa6 (before nanuk_sim.gnss)
BEFORE = {("navigation", 3): "8193d44a4715b6362a2c7010cca7bd1bc835080586490f55857fd711657849de",
          ("navigation", 41): "292ed82fc3927d08d4546ca52225723ddc73bc71008e4a065287bd0e9faf1a57",
          ("fixes", 3): "5ca4232f3f247129277ddf5a6777aa10c96527977e17e532b98f5c0e81afbbab",
          ("fixes", 41): "e735816582279b540eb425c2e0480bcf68236977fb7f32ed999342692c267da6"}


@pytest.mark.parametrize("kind,seed", sorted(BEFORE))
def test_default_fix_stream_and_localisation_are_byte_identical_to_before(kind, seed):
    values = reference_drive(seed) if kind == "navigation" else reference_fixes(seed)
    assert hashlib.sha256(json.dumps(values).encode()).hexdigest() == BEFORE[(kind, seed)]


def test_default_has_no_degradation_and_every_slot_a_fix():
    nav = nav_with()
    assert outage_model(nav.p.gnss) == "no outages, no multipath" and nav.p.localiser.gate_chi2 == 0.0
    seen = []
    drive(nav, 120.0, every_slot=lambda t, x, y, n: seen.append(n.fix is not None))
    assert all(seen) and len(seen) == 600 and nav.loc.rejected == 0


# ---- the outage schedule ------------------------------------------------------------------------------------

def outage_slots(nav, seconds, v=1.0):
    """Sim times of the fix slots without a fix."""
    blank = []
    drive(nav, seconds, v=v, every_slot=lambda t, x, y, n: blank.append(t) if n.fix is None else None)
    return blank


def intervals(times, period=0.2):
    """Runs of consecutive slot times -> [(first, last)]."""
    runs = []
    for t in times:
        if runs and t - runs[-1][1] < 1.5 * period:
            runs[-1][1] = t
        else:
            runs.append([t, t])
    return [tuple(r) for r in runs]


def test_outages_by_distance_start_where_scheduled_and_last_their_length():
    """At 1 m/s: 20 s outages from 50 m, every 100 m: the slots in [50, 70), [150, 170), [250, 270) s have no fix."""
    nav = nav_with(outage_first_m=50.0, outage_every_m=100.0, outage_length_s=20.0)
    runs = intervals(outage_slots(nav, 300.0))
    assert len(runs) == 3
    for (first, last), start in zip(runs, (50.0, 150.0, 250.0)):
        assert first == pytest.approx(start, abs=0.21)          # the first slot at or after the distance
        assert last - first == pytest.approx(20.0 - 0.2, abs=0.21)
    assert nav.degradations.outages[0] == pytest.approx((50.0, 70.0), abs=0.21)


def test_outages_by_distance_follow_the_distance_not_the_time():
    """At 0.5 m/s the same schedule (first 50 m) begins at 100 s; standing still there is none."""
    slow = intervals(outage_slots(nav_with(outage_first_m=50.0, outage_every_m=100.0, outage_length_s=20.0),
                                  250.0, v=0.5))
    assert len(slow) == 1 and slow[0][0] == pytest.approx(100.0, abs=0.21)   # 125 m driven: the next is at 150 m
    still = outage_slots(nav_with(outage_first_m=50.0, outage_every_m=100.0, outage_length_s=20.0), 200.0, v=0.0)
    assert still == []


def test_outages_by_time():
    nav = nav_with(outage_first_s=30.0, outage_every_s=100.0, outage_length_s=10.0)
    runs = intervals(outage_slots(nav, 250.0, v=0.0))
    assert [(round(a, 1), round(b, 1)) for a, b in runs] == [(30.0, 39.8), (130.0, 139.8), (230.0, 239.8)]


def test_random_outages_and_multipath_follow_their_rates_and_are_seeded():
    p = GnssParams(random_outage_rate_per_h=30.0, random_outage_min_s=5.0, random_outage_max_s=30.0,
                   multipath_rate_per_h=60.0, multipath_min_s=2.0, multipath_max_s=8.0, multipath_bias_m=4.0)
    hours = 20.0
    d = Degradations(p, seed=5, t0=0.0)
    for k in range(int(hours * 3600 / 1.0)):
        d.step(float(k), 0.0)
    # Poisson counts: 600 and 1200 expected; 4 sigma
    assert abs(len(d.outages) - 600) < 4 * math.sqrt(600)
    assert abs(len(d.episodes) - 1200) < 4 * math.sqrt(1200)
    lengths = np.array([b - a for a, b in d.episodes])
    assert lengths.min() >= 2.0 and lengths.max() <= 8.0 and np.mean(lengths) == pytest.approx(5.0, abs=0.2)
    same = Degradations(p, seed=5, t0=0.0)
    other = Degradations(p, seed=6, t0=0.0)
    for k in range(3600):
        same.step(float(k), 0.0)
        other.step(float(k), 0.0)
    assert same.outages == d.outages[:len(same.outages)] and same.outages != other.outages[:len(same.outages)]


def test_multipath_biases_the_fixes_by_its_magnitude():
    nav = nav_with(odometry=ZERO_ODOMETRY, multipath_rate_per_h=120.0, multipath_bias_m=4.0, **EXACT_GNSS)
    offsets = []
    drive(nav, 600.0, every_slot=lambda t, x, y, n: offsets.append((t, math.hypot(n.fix[0] - x, n.fix[1] - y))))
    inside = [o for t, o in offsets if any(a <= t < b for a, b in nav.degradations.episodes)]
    outside = [o for t, o in offsets if not any(a <= t < b for a, b in nav.degradations.episodes)]
    assert len(inside) > 100 and len(outside) > 1000
    assert np.median(inside) == pytest.approx(4.0, abs=0.05) and max(outside) < 0.06


# ---- the localiser ------------------------------------------------------------------------------------------

def test_gate_rejects_multipath_fixes_and_keeps_the_pose_without_it_the_bias_gets_in():
    gnss = dict(multipath_rate_per_h=60.0, multipath_bias_m=4.0, multipath_min_s=3.0, multipath_max_s=8.0,
                white_sigma_m=0.1, bias_sigma_m=0.0)
    runs = {}
    for gate in (0.0, 13.8):
        nav = nav_with(odometry={**ZERO_ODOMETRY, "scale_error_std": 0.01}, localiser={"gate_chi2": gate}, **gnss)
        errs = []
        drive(nav, 900.0, omega_at=lambda t: 0.1 * math.sin(t / 40.0), seed=2,
              every_slot=lambda t, x, y, n: errs.append(loc_error(n, x, y)))
        runs[gate] = (nav, errs)
    gated, free = runs[13.8], runs[0.0]
    episodes = gated[0].degradations.episodes
    assert len(episodes) >= 5
    biased_slots = sum(int(round((min(b, 900.0) - a) * 5.0)) for a, b in episodes)
    # every biased fix rejected (give or take the slot at each episode's edges), no clean one
    assert gated[0].loc.rejected == pytest.approx(biased_slots, abs=2 * len(episodes))
    assert max(gated[1]) < 0.5, f"gated: {max(gated[1]):.2f} m"
    assert max(free[1]) > 2.0, f"without the gate the 4 m bias pulls the pose: {max(free[1]):.2f} m"


def test_gate_takes_the_fixes_again_after_max_rejected_s():
    """A bias that stays (multipath episodes of 60 s): rejected for gate_max_rejected_s, then followed."""
    nav = nav_with(odometry=ZERO_ODOMETRY, localiser={"gate_chi2": 13.8, "gate_max_rejected_s": 10.0},
                   multipath_rate_per_h=20.0, multipath_bias_m=5.0, multipath_min_s=60.0, multipath_max_s=60.0,
                   **EXACT_GNSS)
    track = []
    drive(nav, 400.0, seed=1, every_slot=lambda t, x, y, n: track.append((t, loc_error(n, x, y))))
    a, b = nav.degradations.episodes[0]
    assert b < 400.0
    err = dict(track)

    def at(t):
        return err[min(err, key=lambda s: abs(s - t))]
    assert at(a + 5.0) < 0.1                       # rejecting
    assert at(a + 20.0) == pytest.approx(5.0, abs=0.3)   # re-acquired: follows the (biased) fixes
    assert nav.loc.reacquired >= 1


def test_dead_reckoning_drift_in_an_outage_matches_the_odometry_model():
    """A 40 s outage at 1 m/s on a straight line: the localised pose drifts by the odometry's error over the
    40 m: along the track the scale error and the random walk, sigma sqrt((0.02 d)^2 + 0.005^2 d) (the
    model's closed form, WheelOdometryParams), over 40 seeds; across it a fraction of that (heading known)."""
    along, across = [], []
    d = 40.0
    for seed in range(40):
        nav = nav_with(odometry=dict(distance_noise_m_per_sqrt_m=0.005, slip_noise_ratio=0.0),
                       outage_first_m=60.0, outage_every_m=1000.0, outage_length_s=d, **EXACT_GNSS)
        marks = {}

        def mark(t, x, y, n, marks=marks):
            if n.fix is None and "start" not in marks:
                marks["start"] = (n.map_pose(), (x, y))
            if n.fix is None:
                marks["end"] = (n.map_pose(), (x, y))
        drive(nav, 105.0, seed=seed, every_slot=mark)
        (m0, t0), (m1, t1) = marks["start"], marks["end"]
        e0 = np.subtract(m0[:2], t0)
        e1 = np.subtract(m1[:2], t1)
        along.append(e1[0] - e0[0])
        across.append(e1[1] - e0[1])
    model = math.sqrt((0.02 * d) ** 2 + 0.005 ** 2 * d)
    assert float(np.std(along)) == pytest.approx(model, rel=0.3)
    assert float(np.max(np.abs(across))) < 0.5 * model


def test_covariance_grows_in_an_outage_and_recovers_after():
    nav = nav_with(outage_first_m=30.0, outage_every_m=1000.0, outage_length_s=60.0)
    sig, err = [], []
    drive(nav, 150.0, v=0.8, every_slot=lambda t, x, y, n: (sig.append((t, n.loc.position_sigma_m(), n.fix is None)),
                                                             err.append(loc_error(n, x, y))))
    blank = [s for s in sig if s[2]]
    assert len(blank) == 300
    inside = [s for _, s, _ in blank]
    assert all(b >= a for a, b in zip(inside, inside[1:]))        # grows through the outage
    before = [s for t, s, o in sig if t < blank[0][0] and t > 5.0]
    after = [s for t, s, o in sig if t > blank[-1][0] + 20.0]
    assert inside[-1] > 2.0 * max(before)
    assert max(after) < 1.5 * max(before)                          # recovered with the fixes


def test_preset_outage_and_explicit_parameters_win():
    g, loc = apply_preset("outage", GnssParams(), LocaliserParams())
    assert g.outage_every_m == 300.0 and g.outage_length_s == 60.0 and loc.gate_chi2 == 13.8
    g2, _ = apply_preset("outage", GnssParams(outage_every_m=150.0), LocaliserParams())
    assert g2.outage_every_m == 150.0 and g2.outage_first_m == GNSS_PRESETS["outage"]["gnss"]["outage_first_m"]
    nav = SimulatedNavigation(NavigationParams(gnss=GnssParams(preset="outage")))
    assert "60 s every 300 m from 100 m" in outage_model(nav.p.gnss)
    with pytest.raises(ValueError, match="gnss/preset"):
        SimulatedNavigation(NavigationParams(gnss=GnssParams(preset="canopy")))


def test_bad_degradation_parameters_name_the_problem():
    with pytest.raises(ValueError, match="multipath_rate_per_h"):
        GnssParams(multipath_rate_per_h=-1.0).validate()
    with pytest.raises(ValueError, match="random_outage_min_s"):
        GnssParams(random_outage_min_s=40.0).validate()
    with pytest.raises(ValueError, match="outage_length_s"):
        GnssParams(outage_every_m=100.0, outage_length_s=0.0).validate()
    assert dataclasses.asdict(GnssParams())["preset"] == ""
