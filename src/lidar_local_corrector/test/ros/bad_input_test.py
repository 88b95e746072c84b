#!/usr/bin/python3
"""rostest: bad input never crashes the nodelets and never produces a non-finite command.

The corrector nodelets run in a real nodelet manager (corrector.launch). This test publishes on
`points`: a good pit cloud, then empty clouds, all-NaN clouds, clouds mixing NaN/inf with good points,
fewer points than N_LPR, a cloud without z, a truncated cloud, another point layout (float64 x/y/z
between uint8/uint16/float64/int8 fields, organised), and clouds in a frame without TF. Each must give
its documented safe decision (BLIND = stop, or the same decision as the clean cloud), and the
pipeline must still decide on a good cloud afterwards. Further tests: the stale-input rule (without
usable input for stale_timeout_s the corrector publishes BLIND, override and a zero command), a
run-time dynamic_reconfigure change, a ground slope above max_slope (emergency), and the segmentation's
diagnostics (the rate of `points`, staleness, the last cloud's failure).
"""
import math
import os
import sys
import threading
import time
import unittest

import dynamic_reconfigure.client
import numpy as np
import rosnode
import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Twist
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import Bool

from lidar_local_corrector.msg import CorrectorState

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import synthetic_clouds as sc  # noqa: E402

SENSOR_FRAME = "lidar"
SENSOR_HEIGHT = 1.5  # m above base_link (the .test file's static TF)
WAIT_S = 60.0        # longest wait for one answer (s); generous for a loaded 2-core machine
SCENE = sc.PitScene(x_range=(-5.0, 9.0), y_range=(-5.0, 5.0), spacing=0.08, depth=0.6, wall=0.4,
                    pit_x=(2.2, 3.8), pit_y=(-1.4, 0.3))


class Collector:
    """Keeps every state, command and override flag received."""

    def __init__(self):
        self.lock = threading.Condition()
        self.states, self.cmds, self.overrides = [], [], []
        rospy.Subscriber("corrector/state", CorrectorState, self._add, (self.states,), queue_size=500)
        rospy.Subscriber("corrector/cmd_vel", Twist, self._add, (self.cmds,), queue_size=500)
        rospy.Subscriber("corrector/override", Bool, self._add, (self.overrides,), queue_size=500)
        self.diagnostics = {}   # status name -> its last DiagnosticStatus
        rospy.Subscriber("/diagnostics", DiagnosticArray, self._add_diagnostics, queue_size=50)

    def _add_diagnostics(self, msg):
        with self.lock:
            for status in msg.status:
                self.diagnostics[status.name] = (time.time(), status)
            self.lock.notify_all()

    def wait_diagnostic(self, name_part, predicate, timeout_s=WAIT_S, after=0.0):
        """The first status whose name contains name_part, received after wall time `after`, that satisfies
        predicate; None after timeout_s."""
        deadline = time.time() + timeout_s
        with self.lock:
            while True:
                for name, (received, status) in self.diagnostics.items():
                    if name_part in name and received > after and predicate(status):
                        return status
                remaining = deadline - time.time()
                if remaining <= 0 or rospy.is_shutdown():
                    return None
                self.lock.wait(min(remaining, 0.2))

    def _add(self, msg, args):
        with self.lock:
            args[0].append(msg)
            self.lock.notify_all()

    def wait_state(self, predicate, timeout_s=WAIT_S, start=0):
        """The first state from index start on that satisfies predicate, or None after timeout_s."""
        deadline = time.time() + timeout_s
        with self.lock:
            while True:
                for s in self.states[start:]:
                    if predicate(s):
                        return s
                remaining = deadline - time.time()
                if remaining <= 0 or rospy.is_shutdown():
                    return None
                self.lock.wait(min(remaining, 0.2))


class BadInputTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.collector = Collector()
        cls.pub = rospy.Publisher("points", PointCloud2, queue_size=10)
        cls.base = sc.scene_points(SCENE)
        cls.good = sc.to_sensor(cls.base, SENSOR_HEIGHT)
        deadline = time.time() + WAIT_S
        while cls.pub.get_num_connections() == 0 and time.time() < deadline:
            time.sleep(0.1)

    def send(self, make_cloud):
        """Publishes make_cloud(stamp) with a fresh stamp; returns the stamp."""
        stamp = rospy.Time.now()
        self.pub.publish(make_cloud(stamp))
        return stamp

    def decide_on(self, make_cloud, expect_answer=True):
        """Sends the cloud (again, while the pipeline is still starting) until a state with its stamp
        arrives; returns that state (None when expect_answer is False and none came)."""
        deadline = time.time() + WAIT_S
        while time.time() < deadline:
            stamp = self.send(make_cloud)
            state = self.collector.wait_state(lambda s: s.header.stamp == stamp, timeout_s=2.0)
            if state is not None or not expect_answer:
                return state
        self.fail(f"no corrector/state answered a cloud within {WAIT_S} s: is the nodelet manager alive?")

    def good_cloud(self, stamp):
        return sc.xyz_cloud(self.good, SENSOR_FRAME, stamp)

    def assert_avoids_left(self, state, what):
        self.assertIsNotNone(state, what)
        self.assertEqual(state.action, CorrectorState.AVOID, f"{what}: {state}")
        self.assertEqual(state.side, 1, f"{what}: {state}")
        self.assertGreater(state.angular_velocity, 0.0, f"{what}: {state}")

    def assert_blind(self, state, what):
        self.assertIsNotNone(state, what)
        self.assertEqual(state.action, CorrectorState.BLIND, f"{what}: {state}")
        self.assertTrue(state.override, f"{what}: BLIND must stop the robot: {state}")
        self.assertEqual(state.linear_velocity, 0.0, f"{what}: {state}")
        self.assertEqual(state.angular_velocity, 0.0, f"{what}: {state}")

    def assert_commands_finite(self):
        with self.collector.lock:
            cmds = list(self.collector.cmds)
            states = list(self.collector.states)
        self.assertTrue(cmds, "no corrector/cmd_vel received")
        for c in cmds:
            values = (c.linear.x, c.linear.y, c.linear.z, c.angular.x, c.angular.y, c.angular.z)
            self.assertTrue(all(math.isfinite(v) for v in values), f"non-finite command {c}")
        for s in states:
            self.assertTrue(math.isfinite(s.linear_velocity) and math.isfinite(s.angular_velocity), str(s))

    def assert_manager_alive(self):
        manager = rospy.resolve_name("corrector_manager")
        self.assertIn(manager, rosnode.get_node_names(), "the nodelet manager is gone (crashed?)")
        self.assertTrue(rosnode.rosnode_ping(manager, max_count=1), f"{manager} does not answer")

    def test_bad_inputs_are_safe(self):
        self.assert_avoids_left(self.decide_on(self.good_cloud), "clean pit cloud")

        rng = np.random.default_rng(3)
        n_good = len(self.good)
        noisy = self.good.copy()
        bad_rows = rng.choice(n_good, n_good // 5, replace=False)
        noisy[bad_rows[0::3], 0] = np.nan
        noisy[bad_rows[1::3], 1] = np.inf
        noisy[bad_rows[2::3], 2] = -np.inf
        rows = 10
        rich = noisy[: (n_good // rows) * rows]
        nan_only = np.full((1000, 3), np.nan, dtype=np.float32)
        few = self.good[rng.choice(n_good, 100, replace=False)]

        def truncated(stamp):
            msg = self.good_cloud(stamp)
            msg.data = msg.data[: len(msg.data) // 2]
            return msg

        blind_cases = {
            "empty cloud": lambda st: sc.xyz_cloud(np.zeros((0, 3), np.float32), SENSOR_FRAME, st),
            "all-NaN cloud": lambda st: sc.xyz_cloud(nan_only, SENSOR_FRAME, st),
            "100 points (< N_LPR)": lambda st: sc.xyz_cloud(few, SENSOR_FRAME, st),
            "cloud without z": lambda st: sc.cloud_without_z(self.good, SENSOR_FRAME, st),
            "truncated data": truncated,
            "organised empty cloud": lambda st: sc.rich_cloud(np.zeros((0, 3)), SENSOR_FRAME, st, rows=1),
        }
        for what, make in blind_cases.items():
            self.assert_blind(self.decide_on(make), what)
            self.assert_avoids_left(self.decide_on(self.good_cloud), f"clean cloud after the {what}")

        usable_cases = {
            "20% NaN/inf points": lambda st: sc.xyz_cloud(noisy, SENSOR_FRAME, st),
            "float64 x/y/z between extra fields, organised, with NaN/inf":
                lambda st: sc.rich_cloud(rich, SENSOR_FRAME, st, rows=rows),
            "big-endian float32": lambda st: sc.xyz_cloud(self.good, SENSOR_FRAME, st, big_endian=True),
        }
        for what, make in usable_cases.items():
            self.assert_avoids_left(self.decide_on(make), what)

        for what, frame in (("frame without TF", "no_such_frame"), ("empty frame_id", "")):
            skipped = self.decide_on(lambda st: sc.xyz_cloud(self.good, frame, st), expect_answer=False)
            self.assertIsNone(skipped, f"{what}: the cloud must be skipped, got {skipped}")
            self.assert_avoids_left(self.decide_on(self.good_cloud), f"clean cloud after the {what}")

        self.assert_commands_finite()
        self.assert_manager_alive()

    def test_diagnostics_rate_staleness_and_failure(self):
        ok, error = DiagnosticStatus.OK, DiagnosticStatus.ERROR
        # Clouds at 10 Hz: the rate (over the last 10 reports, 1 s apart) and the segmentation are OK.
        deadline, rate_ok, seg_ok = time.time() + WAIT_S, None, None
        while (rate_ok is None or seg_ok is None) and time.time() < deadline:
            self.send(self.good_cloud)
            rospy.sleep(0.1)
            rate_ok = self.collector.wait_diagnostic("/points topic status", lambda s: s.level == ok, 0.0)
            seg_ok = self.collector.wait_diagnostic("ground segmentation", lambda s: s.level == ok, 0.0)
        self.assertIsNotNone(rate_ok, "the points topic status never became OK at 10 Hz")
        self.assertIsNotNone(seg_ok, "the ground segmentation status never became OK")
        values = {kv.key: kv.value for kv in seg_ok.values}
        self.assertGreater(int(values["ground points"]), 0, str(seg_ok))
        self.assertIn("mode", seg_ok.message)

        # Clouds without z at 10 Hz: the segmentation reports why the last cloud gave nothing.
        sent, deadline, failed = time.time(), time.time() + WAIT_S, None
        while failed is None and time.time() < deadline:
            self.send(lambda st: sc.cloud_without_z(self.good, SENSOR_FRAME, st))
            rospy.sleep(0.1)
            failed = self.collector.wait_diagnostic("ground segmentation", lambda s: s.level == error, 0.0,
                                                    after=sent)
        self.assertIsNotNone(failed, "no ERROR after a cloud without z")
        self.assertIn("not segmented", failed.message)
        self.assertIn("z", failed.message)

        # Silence: stale after stale_timeout_s, and the rate falls below points_min_rate_hz.
        stale = self.collector.wait_diagnostic("ground segmentation", lambda s: "no cloud for" in s.message,
                                               after=time.time())
        self.assertIsNotNone(stale, "the segmentation never reported its input stale")
        self.assertEqual(stale.level, error)
        slow = self.collector.wait_diagnostic("/points topic status", lambda s: s.level == error,
                                              after=time.time())
        self.assertIsNotNone(slow, "the points topic status stayed OK without clouds")
        self.assert_avoids_left(self.decide_on(self.good_cloud), "clean cloud after the silence")

    def test_reconfigure_changes_decision(self):
        self.assert_avoids_left(self.decide_on(self.good_cloud), "clean pit cloud")
        client = dynamic_reconfigure.client.Client("local_corrector", timeout=WAIT_S)
        original = client.get_configuration(timeout=WAIT_S)["lookahead_distance"]
        try:
            # The pit starts 2.2 m ahead: a 1.5 m corridor does not reach it.
            client.update_configuration({"lookahead_distance": 1.5})
            state = self.decide_on(self.good_cloud)
            self.assertEqual(state.action, CorrectorState.NONE, str(state))
            self.assertFalse(state.obstacle, str(state))
            self.assertFalse(state.override, str(state))
            # An invalid value is rejected (the core's validate) and the previous one stays in force.
            in_force = client.update_configuration({"k_warn": 5.0, "k_crit": 1.0})
            self.assertEqual((in_force["k_warn"], in_force["k_crit"]), (1.0, 3.0),
                             "rejected values not reverted")
            self.assertEqual(in_force["lookahead_distance"], 1.5)
            state = self.decide_on(self.good_cloud)
            self.assertEqual(state.action, CorrectorState.NONE, str(state))
        finally:
            client.update_configuration({"lookahead_distance": original, "k_warn": 1.0, "k_crit": 3.0})
        self.assert_avoids_left(self.decide_on(self.good_cloud), "clean pit cloud after the reconfiguration")

    def test_stale_input_stops(self):
        self.assert_avoids_left(self.decide_on(self.good_cloud), "clean pit cloud")
        stale_timeout = rospy.get_param("local_corrector/stale_timeout_s")

        # Clouds keep coming but cannot be transformed: the corrector sees nothing and must stop.
        start = len(self.collector.states)
        deadline = time.time() + WAIT_S
        state = None
        while state is None and time.time() < deadline:
            self.send(lambda st: sc.xyz_cloud(self.good, "no_such_frame", st))
            state = self.collector.wait_state(lambda s: s.action == CorrectorState.BLIND, 0.1, start)
        self.assert_blind(state, "clouds without TF")
        self.assertIn("no input", state.reason)
        self.assertIn(f"{stale_timeout:.2f}", state.reason)

        # Silence: BLIND goes on being published, with zero commands and override true.
        start = len(self.collector.states)
        blind = [self.collector.wait_state(lambda s: s.action == CorrectorState.BLIND, WAIT_S, start)]
        blind.append(self.collector.wait_state(
            lambda s: s.action == CorrectorState.BLIND and s is not blind[0], WAIT_S, start))
        for s in blind:
            self.assert_blind(s, "no input at all")
        with self.collector.lock:
            self.assertTrue(self.collector.overrides[-1].data)
            last = self.collector.cmds[-1]
        self.assertEqual((last.linear.x, last.angular.z), (0.0, 0.0))

        # And it recovers as soon as a usable cloud arrives.
        self.assert_avoids_left(self.decide_on(self.good_cloud), "clean cloud after the silence")
        self.assert_commands_finite()
        self.assert_manager_alive()

    def test_steep_slope_emergency(self):
        """Ground tilted by 0.55 rad (31.5 deg, above max_slope = 30 deg): slope CRITICAL, emergency halt
        or back-up (paper Algorithm 1), override, never forward. Runs last (alphabetically): it leaves
        the slope window and the emergency sequence behind."""
        self.assert_avoids_left(self.decide_on(self.good_cloud), "clean pit cloud")
        tilt = 0.55  # rad
        flat = sc.scene_points(sc.PitScene(**{**SCENE.__dict__, "pit": False}))
        flat[:, 2] += np.float32(math.tan(tilt)) * flat[:, 0]
        steep = sc.to_sensor(flat, SENSOR_HEIGHT)
        state = self.decide_on(lambda st: sc.xyz_cloud(steep, SENSOR_FRAME, st))
        self.assertAlmostEqual(state.slope, tilt, delta=0.02, msg=str(state))  # eq. 4
        self.assertEqual(state.slope_state, CorrectorState.CRITICAL, str(state))
        emergency = (CorrectorState.EMERGENCY_HALT, CorrectorState.EMERGENCY_BACKUP)
        self.assertIn(state.action, emergency, str(state))
        self.assertTrue(state.override, str(state))
        self.assertLessEqual(state.linear_velocity, 0.0, str(state))
        self.assert_commands_finite()


if __name__ == "__main__":
    rospy.init_node("bad_input_test")
    rostest.rosrun("lidar_local_corrector", "bad_input_test", BadInputTest, sys.argv)
