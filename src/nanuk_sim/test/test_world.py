"""Short headless pybullet runs without ROS: straight driving, left turn sign, command timeout and
limits, events (hazard, goal, stuck), determinism for a seed, kinematics inverse."""
import math

import numpy as np
import pytest
from nav_geometry.angles import yaw_of_quaternion

from nanuk_sim import procedural as P
from nanuk_sim.vehicle import CommandLimiter, VehicleParams, body_twist, wheel_rates
from nanuk_sim.world import GOAL_REACHED, HAZARD_ENTERED, RESET, STUCK, SimParams, Simulation


def run(sim, v, w, seconds, refresh_s=0.1):
    """Drive with (v, w), re-sent every refresh_s of sim time like a controller would."""
    steps = int(round(seconds / sim.dt))
    every = max(1, int(round(refresh_s / sim.dt)))
    for i in range(steps):
        if i % every == 0:
            sim.set_command(v, w)
        sim.step()


@pytest.fixture
def flat_sim():
    sim = Simulation(SimParams())
    sim.load(P.generate("flat", 0), (0.0, 0.0, 0.0), (40.0, 0.0))
    run(sim, 0.0, 0.0, 1.0)
    yield sim
    sim.close()


def test_straight_on_flat_goes_straight_and_far(flat_sim):
    x0 = flat_sim.pose()[0]
    run(flat_sim, 0.8, 0.0, 10.0)
    pos, q = flat_sim.pose()
    # 10 s at 0.8 m/s minus the 0.53 s ramp-up at 1.5 m/s^2: 7.79 m; allow tyre slip.
    assert 7.0 < pos[0] - x0[0] < 8.0
    assert abs(pos[1]) < 0.1 and abs(yaw_of_quaternion(*q)) < 0.02
    assert abs(pos[2] - 0.165) < 0.01


def test_left_turn_yaws_positive(flat_sim):
    run(flat_sim, 0.0, 0.8, 2.0)
    y1 = yaw_of_quaternion(*flat_sim.pose()[1])
    assert y1 > 0.5
    run(flat_sim, 0.5, 0.5, 3.0)
    pos, q = flat_sim.pose()
    assert yaw_of_quaternion(*q) > y1 + 0.8 and pos[1] > 0.3      # arc to the left: yaw grows, y becomes positive
    _, ang = flat_sim.twist_body()
    assert 0.35 < ang[2] < 0.65                        # yaw rate tracks the command (0.5 rad/s)


def test_right_turn_yaws_negative(flat_sim):
    run(flat_sim, 0.4, -0.6, 2.0)
    assert yaw_of_quaternion(*flat_sim.pose()[1]) < -0.5


def test_stale_command_stops_the_vehicle(flat_sim):
    flat_sim.set_command(1.0, 0.0)
    for _ in range(int(3.0 / flat_sim.dt)):
        flat_sim.step()
    lin, _ = flat_sim.twist_body()
    assert abs(lin[0]) < 0.05                          # held 0.5 s, then braked to zero
    assert flat_sim.pose()[0][0] < 1.0


def test_nan_command_is_zero(flat_sim):
    run(flat_sim, float("nan"), float("inf"), 1.0)
    assert np.all(np.isfinite(flat_sim.pose()[0])) and abs(flat_sim.pose()[0][0]) < 0.01


def test_limits():
    p = VehicleParams()
    lim = CommandLimiter(p)
    v, w = lim.step(5.0, -9.0, 0.01)
    assert math.isclose(v, p.max_accel_mps2 * 0.01) and math.isclose(w, -p.max_alpha_rps2 * 0.01)
    for _ in range(1000):
        v, w = lim.step(5.0, -9.0, 0.01)
    assert v == p.max_v_mps and w == -p.max_omega_rps
    left, right = wheel_rates(1.0, 2.0, p)
    assert max(abs(left), abs(right)) <= p.max_wheel_rate_rps + 1e-12
    assert left / right == pytest.approx((1.0 - 2.0 * p.track_factor * p.track_m / 2) /
                                         (1.0 + 2.0 * p.track_factor * p.track_m / 2))
    assert body_twist(*wheel_rates(0.3, 0.4, p), p) == pytest.approx((0.3, 0.4))
    left, right = wheel_rates(0.0, 1.0, p)
    assert right > 0 > left                            # positive omega = left turn: right side faster


def test_goal_reached_event(flat_sim):
    flat_sim.goal = (4.0, 0.0)
    run(flat_sim, 0.8, 0.0, 6.0)
    types = [e.type for e in flat_sim.take_events()]
    assert types.count(GOAL_REACHED) == 1 and RESET in types


def test_baseline_meets_a_pit_on_the_line():
    """Driving the straight line on `pits` enters a hazard (and, in a deep pit, gets stuck)."""
    sim = Simulation(SimParams())
    t = P.generate("pits", 3)
    sim.load(t, (0.0, 0.0, 0.0), (40.0, 0.0))
    events = []
    for _ in range(40):
        run(sim, 0.8, 0.0, 1.0)
        events += sim.take_events()
        if any(e.type == STUCK for e in events):
            break
    entered = [e for e in events if e.type == HAZARD_ENTERED]
    assert entered, "driving straight through the pits course never entered a hazard"
    # Independent check of the event: a hazard cell lies under the 1.0 x 0.67 m footprint (heading ~east).
    e = entered[0]
    dx, dy = np.meshgrid(np.linspace(-0.55, 0.55, 23), np.linspace(-0.4, 0.4, 17))
    assert t.hazard_at(e.position[0] + dx.ravel(), e.position[1] + dy.ravel()).any()
    sim.close()


def test_deterministic_for_a_seed():
    def trace():
        sim = Simulation(SimParams(seed=5))
        sim.load(P.generate("rugged", 5), (0.0, 0.0, 0.0), (40.0, 0.0))
        run(sim, 0.7, 0.2, 3.0)
        pts, _, _ = sim.scan()
        pos, q = sim.pose()
        sim.close()
        return pos, q, pts
    a, b = trace(), trace()
    for x, y in zip(a, b):
        assert np.array_equal(x, y)
