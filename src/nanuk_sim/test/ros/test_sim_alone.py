#!/usr/bin/python3
"""rostest: sim_node alone publishes /clock, odom, TF, points (fields, frame), latched terrain topics,
follows cmd_vel and answers sim/reset (good and bad requests)."""
import math
import threading
import unittest

import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import OccupancyGrid, Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs import point_cloud2
from sensor_msgs.msg import PointCloud2

from nanuk_sim.msg import SimEvent
from nanuk_sim.srv import Reset, ResetRequest

WAIT = 90.0   # wall seconds to wait for a message: generous, this is not a speed test
MOUNT_HEIGHT = 0.165 + 0.5   # wheel radius + lidar mount z (config/sim.yaml): lidar above flat ground, m


class Latest:
    """Keeps the last message of a topic and lets a test wait for a condition on it."""

    def __init__(self, topic, cls):
        self.msg, self.all, self.cv = None, [], threading.Condition()
        rospy.Subscriber(topic, cls, self._cb, queue_size=50)

    def _cb(self, m):
        with self.cv:
            self.msg = m
            self.all.append(m)
            self.cv.notify_all()

    def wait(self, pred=lambda m: True, timeout=WAIT):
        with self.cv:
            ok = self.cv.wait_for(lambda: self.msg is not None and pred(self.msg), timeout)
        return self.msg if ok else None


class SimAlone(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_sim_alone")
        cls.clock = Latest("/clock", Clock)
        cls.odom = Latest("odom", Odometry)
        cls.gt = Latest("ground_truth/odom", Odometry)
        cls.points = Latest("points", PointCloud2)
        cls.events = Latest("sim/events", SimEvent)
        cls.hazards = Latest("terrain_hazards", OccupancyGrid)
        cls.goal = Latest("sim/goal", PoseStamped)
        cls.cmd = rospy.Publisher("cmd_vel", Twist, queue_size=1)
        cls.tf_buf = tf2_ros.Buffer()
        cls.tf_listener = tf2_ros.TransformListener(cls.tf_buf)

    def test_1_clock_advances(self):
        first = self.clock.wait()
        self.assertIsNotNone(first, "no /clock from sim_node")
        t0 = first.clock.to_sec()
        later = self.clock.wait(lambda m: m.clock.to_sec() > t0 + 0.5)
        self.assertIsNotNone(later, "/clock does not advance")

    def test_2_odom_and_tf(self):
        od = self.odom.wait()
        self.assertIsNotNone(od, "no odom")
        self.assertEqual(od.header.frame_id, "odom")
        self.assertEqual(od.child_frame_id, "base_link")
        p = od.pose.pose.position
        self.assertTrue(all(math.isfinite(v) for v in (p.x, p.y, p.z)))
        self.assertAlmostEqual(p.z, 0.165, delta=0.03, msg="base_link should rest at wheel-radius height on flat")
        gt = self.gt.wait()
        self.assertEqual(gt.header.frame_id, "map")
        for parent, child in (("odom", "base_link"), ("base_link", "lidar"), ("map", "odom"), ("map", "lidar")):
            self.assertTrue(self.tf_buf.can_transform(parent, child, rospy.Time(0), rospy.Duration(WAIT)),
                            f"no TF {parent} -> {child}")
        t = self.tf_buf.lookup_transform("base_link", "lidar", rospy.Time(0), rospy.Duration(WAIT))
        self.assertAlmostEqual(t.transform.translation.z, 0.5, places=6)

    def test_3_points(self):
        pc = self.points.wait(lambda m: m.width > 100)
        self.assertIsNotNone(pc, "no points")
        self.assertEqual(pc.header.frame_id, "lidar")
        self.assertEqual([f.name for f in pc.fields], ["x", "y", "z", "intensity", "ring"])
        pts = list(point_cloud2.read_points(pc, field_names=("x", "y", "z", "intensity", "ring")))
        self.assertEqual(len(pts), pc.width)
        self.assertTrue(all(all(math.isfinite(v) for v in q[:4]) for q in pts))
        rings = {q[4] for q in pts}
        self.assertTrue(rings <= set(range(16)) and len(rings) >= 4, f"rings {sorted(rings)}")
        # Flat ground: every return hits the plane MOUNT_HEIGHT below the (level) sensor.
        zs = sorted(q[2] for q in pts)
        self.assertAlmostEqual(zs[len(zs) // 2], -MOUNT_HEIGHT, delta=0.1)
        # Upward beams (rings 8..15) see nothing on flat ground: no-hit rays are dropped.
        self.assertFalse(any(q[4] >= 8 for q in pts), "rays above the horizon cannot hit flat ground")

    def test_4_latched_terrain(self):
        og = self.hazards.wait()
        self.assertIsNotNone(og, "no terrain_hazards")
        self.assertEqual(og.header.frame_id, "map")
        self.assertEqual(og.info.width * og.info.height, len(og.data))
        g = self.goal.wait()
        self.assertAlmostEqual(g.pose.position.x, 20.0, places=3)

    def test_5_cmd_vel_moves_forward(self):
        x0 = self.gt.wait().pose.pose.position.x
        stop = threading.Event()

        def drive():
            r = rospy.Rate(20)
            while not stop.is_set() and not rospy.is_shutdown():
                self.cmd.publish(_fwd(0.8))
                r.sleep()
        th = threading.Thread(target=drive, daemon=True)
        th.start()
        moved = self.gt.wait(lambda m: m.pose.pose.position.x > x0 + 2.0)
        stop.set()
        th.join()
        self.assertIsNotNone(moved, "the vehicle did not move 2 m forward under cmd_vel 0.8 m/s")
        self.assertLess(abs(moved.pose.pose.position.y), 0.3, "driving straight drifted sideways")

    def test_6_reset(self):
        rospy.wait_for_service("sim/reset", WAIT)
        reset = rospy.ServiceProxy("sim/reset", Reset)
        n_before = len(self.events.all)
        bad = reset(ResetRequest(terrain="nosuchterrain", seed=1, use_default_poses=True))
        self.assertFalse(bad.success)
        self.assertIn("unknown terrain", bad.message)
        ok = reset(ResetRequest(terrain="pits", seed=2, use_default_poses=False, start_x=1.0, start_y=0.5,
                                start_yaw=0.3, goal_x=15.0, goal_y=1.0))
        self.assertTrue(ok.success, ok.message)
        ev = self.events.wait(lambda m: m.type == SimEvent.RESET and len(self.events.all) > n_before)
        self.assertIsNotNone(ev, "no RESET event")
        g = self.goal.wait(lambda m: abs(m.pose.position.x - 15.0) < 1e-6)
        self.assertIsNotNone(g, "sim/goal not updated by reset")
        gt = self.gt.wait(lambda m: abs(m.pose.pose.position.x - 1.0) < 0.1 and abs(m.pose.pose.position.y - 0.5) < 0.1)
        self.assertIsNotNone(gt, "vehicle not at the requested start after reset")


def _fwd(v):
    t = Twist()
    t.linear.x = v
    return t


if __name__ == "__main__":
    rostest.rosrun("nanuk_sim", "sim_alone", SimAlone)
