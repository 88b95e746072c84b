#!/usr/bin/python3
"""rostest of the global planner (node or nodelet) on the synthetic ridge bundle of make_synthetic_bundle.py.

Expected values come from the GeoTIFF itself (read here with rasterio), not from the planner's code.
The robot sits at ROBOT_XY in map (static TF published by the .test file).
"""
import math
import os
import shutil
import sys
import unittest

import numpy as np
import rasterio
import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import OccupancyGrid, Path
from nav_msgs.srv import GetPlan, GetPlanRequest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import make_synthetic_bundle as synth  # noqa: E402  (the map's layout constants)

ROBOT_XY = (-60.0, -20.0)  # metres in map, as in the .test files
WAIT_S = 60.0


def pose(x: float, y: float, frame: str = "map") -> PoseStamped:
    p = PoseStamped()
    p.header.frame_id = frame
    p.pose.position.x = x
    p.pose.position.y = y
    p.pose.orientation.w = 1.0
    return p


FILLED_COST_PENALTY = 0.2  # ~filled_cost_penalty in the .test files


def expected_occupancy(cost: np.ndarray, inside: np.ndarray) -> np.ndarray:
    """OccupancyGrid rule (ROS map convention): -1 unknown outside the DEM region, 100 lethal where the
    cost is NaN inside it, else round(99 * cost) clamped to 0..99; rows flipped (row 0 = south)."""
    scaled = np.clip(np.floor(cost.astype(np.float64) * 99.0 + 0.5), 0, 99)
    occ = np.where(~inside, -1, np.where(np.isfinite(cost), scaled, 100))
    return occ[::-1, :].astype(np.int8)


class GlobalPlannerTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_global_planner")
        cls.bundle = rospy.get_param("/synthetic_bundle").strip()
        with rasterio.open(os.path.join(cls.bundle, "costmap.tif")) as ds:
            bands = dict(zip(ds.descriptions, range(1, ds.count + 1)))
            cls.cost = ds.read(bands["cost"])
            cls.filled = ds.read(bands["filled"]) != 0
            cls.res = ds.transform.a
            cls.xmin, cls.ymax = ds.transform.c, ds.transform.f
            radius = float(ds.tags()["radius_m"])
        cls.rows, cls.cols = cls.cost.shape
        x = cls.xmin + (np.arange(cls.cols) + 0.5) * cls.res
        y = cls.ymax - (np.arange(cls.rows) + 0.5) * cls.res
        cls.inside = np.hypot(x[None, :], y[:, None]) <= radius  # the DEM region circle
        cls.search_cost = np.where(cls.filled, cls.cost + np.float32(FILLED_COST_PENALTY), cls.cost)

    @classmethod
    def tearDownClass(cls):
        if os.path.basename(cls.bundle).startswith("dem_synthetic_bundle"):
            shutil.rmtree(cls.bundle, ignore_errors=True)

    # ---- helpers ---------------------------------------------------------------------------------
    def cell(self, x: float, y: float) -> tuple:
        return int(math.floor((self.ymax - y) / self.res)), int(math.floor((x - self.xmin) / self.res))

    def make_plan(self, start: PoseStamped, goal: PoseStamped, tolerance: float = 0.0):
        rospy.wait_for_service("make_plan", timeout=WAIT_S)
        req = GetPlanRequest(start=start, goal=goal, tolerance=tolerance)
        return rospy.ServiceProxy("make_plan", GetPlan)(req).plan

    def assert_valid_path(self, path: Path, start_xy: tuple, goal_xy: tuple):
        self.assertEqual(path.header.frame_id, "map")
        self.assertGreater(len(path.poses), 1)
        xy = np.array([[p.pose.position.x, p.pose.position.y] for p in path.poses])
        self.assertEqual(self.cell(*xy[0]), self.cell(*start_xy))
        self.assertEqual(self.cell(*xy[-1]), self.cell(*goal_xy))
        steps = np.hypot(*np.diff(xy, axis=0).T)
        for p, q in zip(path.poses[:-1], path.poses[1:]):  # orientation along the path
            dx, dy = q.pose.position.x - p.pose.position.x, q.pose.position.y - p.pose.position.y
            yaw = 2.0 * math.atan2(p.pose.orientation.z, p.pose.orientation.w)
            self.assertAlmostEqual(math.remainder(yaw - math.atan2(dy, dx), 2 * math.pi), 0.0, places=5)
        for x, y in xy:  # every pose is in a traversable cell
            r, c = self.cell(x, y)
            self.assertTrue(np.isfinite(self.cost[r, c]))
        if self.straightened():
            # Straight segments between cell centres, densified: poses at most one cell apart, and where the
            # heading turns (a vertex) the pose is a cell centre.
            self.assertTrue(np.all(steps <= self.res + 1e-6), "densified poses more than a cell apart")
            self.assertTrue(np.all(steps >= 1e-6), "repeated poses")
            heading = np.arctan2(*np.diff(xy, axis=0).T[::-1])
            turns = np.flatnonzero(np.abs(np.angle(np.exp(1j * np.diff(heading)))) > 1e-6) + 1
            for x, y in xy[np.r_[0, turns, len(xy) - 1]]:
                self.assert_cell_centre(x, y)
            return xy
        self.assertTrue(np.all(steps <= self.res * math.sqrt(2) + 1e-6), "poses are not neighbouring cells")
        self.assertTrue(np.all(steps >= self.res - 1e-6), "repeated poses")
        for x, y in xy:  # every pose is a cell centre
            self.assert_cell_centre(x, y)
        return xy

    def assert_cell_centre(self, x: float, y: float):
        r, c = self.cell(x, y)
        self.assertAlmostEqual(x, self.xmin + (c + 0.5) * self.res, places=6)
        self.assertAlmostEqual(y, self.ymax - (r + 0.5) * self.res, places=6)

    @staticmethod
    def straightened() -> bool:
        return bool(rospy.get_param("global_planner/path_straightening"))

    def polyline_cost(self, xy: np.ndarray, k: float) -> float:
        """The route's cost integrated by dense sampling (1000 points per cell length): sum of dl (1 + k C)."""
        total = 0.0
        for a, b in zip(xy[:-1], xy[1:]):
            length = float(np.hypot(*(b - a)))
            n = max(1, int(math.ceil(1000 * length / self.res)))
            t = (np.arange(n) + 0.5) / n
            pts = a[None, :] + t[:, None] * (b - a)[None, :]
            rows = np.floor((self.ymax - pts[:, 1]) / self.res).astype(int)
            cols = np.floor((pts[:, 0] - self.xmin) / self.res).astype(int)
            total += float((length / n * (1.0 + k * self.search_cost[rows, cols].astype(np.float64))).sum())
        return total

    def wait_for_status(self, name: str, accept, publish=None) -> DiagnosticStatus:
        """The first status '<node>: name' on /diagnostics that `accept` takes, calling `publish` (if given)
        before each wait; fails after WAIT_S with the last status seen."""
        last = None
        deadline = rospy.Time.now() + rospy.Duration(WAIT_S)
        while rospy.Time.now() < deadline and not rospy.is_shutdown():
            if publish:
                publish()
            msg = rospy.wait_for_message("/diagnostics", DiagnosticArray, timeout=WAIT_S)
            for status in msg.status:
                if status.name.endswith(": " + name):
                    last = status
                    if accept(status):
                        return status
        self.fail(f"no accepted '{name}' status on /diagnostics; last seen: {last}")

    # ---- tests -----------------------------------------------------------------------------------
    def test_global_costmap(self):
        grid = rospy.wait_for_message("global_costmap", OccupancyGrid, timeout=WAIT_S)
        self.assertEqual(grid.header.frame_id, "map")
        self.assertEqual((grid.info.width, grid.info.height), (self.cols, self.rows))
        self.assertAlmostEqual(grid.info.resolution, self.res, places=6)
        self.assertAlmostEqual(grid.info.origin.position.x, self.xmin)
        self.assertAlmostEqual(grid.info.origin.position.y, self.ymax - self.rows * self.res)
        data = np.array(grid.data, dtype=np.int8).reshape(self.rows, self.cols)
        np.testing.assert_array_equal(data, expected_occupancy(self.search_cost, self.inside))
        # Outside the circle -1 (unknown), the steep block 100 (lethal), the ridge 99 (the highest cost),
        # the plain 5 (cost 0.05), the filled patch 25 (0.05 + the penalty 0.2). Row 0 = south.
        def at(x, y):
            return data[int(math.floor((y - (self.ymax - self.rows * self.res)) / self.res)),
                        int(math.floor((x - self.xmin) / self.res))]
        self.assertEqual(data[0, 0], -1)
        self.assertEqual(data[-1, -1], -1)
        self.assertEqual(int(np.sum(data == -1)), int(np.sum(~self.inside)))
        self.assertEqual(at(*[sum(synth.STEEP_XY_M) / 2] * 2), 100)
        self.assertEqual(int(np.sum(data == 100)), int(np.sum(self.inside & ~np.isfinite(self.cost))))
        self.assertGreater(int(np.sum(data == 100)), 0)
        self.assertEqual(at(0.0, 0.0), 99)
        self.assertEqual(at(-60.0, 0.0), 5)
        self.assertEqual(at(sum(synth.FILLED_X_M) / 2, sum(synth.FILLED_Y_M) / 2), 25)

    def test_path_goes_around_the_ridge_through_the_gap(self):
        start, goal = (-60.0, 0.0), (60.0, 0.0)
        path = self.make_plan(pose(*start), pose(*goal))
        xy = self.assert_valid_path(path, start, goal)
        cells = [self.cell(x, y) for x, y in xy]
        ridge = [(r, c) for r, c in cells if self.cost[r, c] >= synth.RIDGE_COST]
        self.assertEqual(ridge, [], "the path crosses ridge cells")
        # Where the route crosses the ridge line, by the centres of the cells its poses are in (straightened
        # poses lie between cell centres; the ridge and the gap are made of whole cells).
        centres = [(self.xmin + (c + 0.5) * self.res, self.ymax - (r + 0.5) * self.res) for r, c in cells]
        in_gap = [(x, y) for x, y in centres if synth.RIDGE_X_M[0] <= x < synth.RIDGE_X_M[1]]
        self.assertTrue(in_gap, "the path never crosses the ridge line")
        self.assertTrue(all(synth.GAP_Y_M[0] <= y < synth.GAP_Y_M[1] for _, y in in_gap),
                        f"the path crosses x = 0 outside the gap: {in_gap}")

    def test_straightened_route_costs_no_more_than_the_8_connected_optimum(self):
        """With ~path_straightening the route across the plain is a few straight segments (headings that are
        not multiples of 45 deg), cheaper than the 8-connected optimum (MCP_Geometric, independent of the
        planner), and no longer the staircase; without it, the A*'s path at the optimum."""
        from skimage.graph import MCP_Geometric
        k = float(rospy.get_param("global_planner/cost_weight"))
        start, goal = (-70.0, -50.0), (-10.0, -25.0)  # on the plain, south-west of the ridge
        xy = self.assert_valid_path(self.make_plan(pose(*start), pose(*goal)), start, goal)
        c = np.where(np.isfinite(self.search_cost), 1.0 + k * self.search_cost.astype(np.float64), np.inf)
        s, g = self.cell(*start), self.cell(*goal)
        cum, _ = MCP_Geometric(c, fully_connected=True).find_costs([s], [g])
        optimum = cum[g] * self.res
        cost = self.polyline_cost(xy, k)
        heading = np.degrees(np.arctan2(*np.diff(xy, axis=0).T[::-1]))
        off_grid = np.abs(np.remainder(heading + 22.5, 45.0) - 22.5) > 1e-3
        if self.straightened():
            self.assertLessEqual(cost, optimum * (1 + 1e-3))
            self.assertTrue(off_grid.any(), "no segment off the 8 grid headings: not straightened")
        else:
            self.assertAlmostEqual(cost / optimum, 1.0, delta=1e-3)
            self.assertFalse(off_grid.any())

    def test_start_from_tf_when_start_frame_is_empty(self):
        goal = (50.0, -40.0)
        path = self.make_plan(pose(0.0, 0.0, frame=""), pose(*goal))
        self.assert_valid_path(path, ROBOT_XY, goal)

    def test_goal_in_untraversable_cell_gives_empty_plan(self):
        corner = (95.0, 95.0)  # inside the raster, outside the circle: NaN
        r, c = self.cell(*corner)
        self.assertFalse(np.isfinite(self.cost[r, c]))
        self.assertEqual(len(self.make_plan(pose(-60.0, 0.0), pose(*corner)).poses), 0)
        # With a tolerance the goal may move to the nearest traversable cell (within 40 m here).
        path = self.make_plan(pose(-60.0, 0.0), pose(*corner), tolerance=40.0)
        self.assertGreater(len(path.poses), 1)
        end = path.poses[-1].pose.position
        self.assertLessEqual(math.hypot(end.x - corner[0], end.y - corner[1]), 40.0)

    def test_filled_cells_cost_the_penalty(self):
        """A path along the middle row of the filled patch goes around it: with k = 10, crossing its 10 m
        costs 10 m * k * 0.2 = 20 more, the way round its 20 m height about 8.3 m * (1 + k * 0.05) = 12.4
        more. Without the penalty the straight line (through the patch) would be the cheapest."""
        y = sum(synth.FILLED_Y_M) / 2
        start, goal = (synth.FILLED_X_M[0] - 10.0, y), (synth.FILLED_X_M[1] + 10.0, y)
        xy = self.assert_valid_path(self.make_plan(pose(*start), pose(*goal)), start, goal)
        on_filled = [(px, py) for px, py in xy if self.filled[self.cell(px, py)]]
        self.assertEqual(on_filled, [], "the path crosses the filled patch despite the penalty")

    def test_goal_outside_map_gives_empty_plan(self):
        self.assertEqual(len(self.make_plan(pose(-60.0, 0.0), pose(500.0, 0.0)).poses), 0)

    def test_goal_topic_plans_from_tf(self):
        goal = (30.0, -50.0)
        received = []
        sub = rospy.Subscriber("global_path", Path, lambda m: received.append(m))
        pub = rospy.Publisher("move_base_simple/goal", PoseStamped, queue_size=1, latch=True)

        def reached() -> bool:
            return any(m.poses and self.cell(m.poses[-1].pose.position.x, m.poses[-1].pose.position.y)
                       == self.cell(*goal) for m in received)

        deadline = rospy.Time.now() + rospy.Duration(WAIT_S)
        while not reached() and rospy.Time.now() < deadline and not rospy.is_shutdown():
            pub.publish(pose(*goal))
            rospy.sleep(0.5)
        sub.unregister()
        self.assertTrue(reached(), "no global_path to the goal sent on move_base_simple/goal")
        path = next(m for m in received if m.poses and self.cell(m.poses[-1].pose.position.x,
                                                                  m.poses[-1].pose.position.y) == self.cell(*goal))
        self.assert_valid_path(path, ROBOT_XY, goal)

    def test_local_costmap_is_the_window_around_the_robot(self):
        grid = rospy.wait_for_message("local_costmap", OccupancyGrid, timeout=WAIT_S)
        n = int(round(30.0 / self.res))
        self.assertEqual((grid.info.width, grid.info.height), (n, n))
        self.assertEqual(grid.header.frame_id, "map")
        ox, oy = grid.info.origin.position.x, grid.info.origin.position.y
        # The window holds the robot near its centre and is aligned with the global cells.
        self.assertLess(abs(ox + n * self.res / 2 - ROBOT_XY[0]), self.res + 1e-6)
        self.assertLess(abs(oy + n * self.res / 2 - ROBOT_XY[1]), self.res + 1e-6)
        data = np.array(grid.data, dtype=np.int8).reshape(n, n)
        full = expected_occupancy(self.search_cost, self.inside)  # row 0 = south
        ymin = self.ymax - self.rows * self.res
        c0, r0 = int(round((ox - self.xmin) / self.res)), int(round((oy - ymin) / self.res))
        np.testing.assert_array_equal(data, full[r0:r0 + n, c0:c0 + n])

    def test_diagnostics_after_a_good_and_a_bad_goal(self):
        """planning is OK after a good goal, WARN naming the reason after a bad one, OK again after a good
        one; the goal status names where the last goal came from; the maps and the (static) pose are OK."""
        OK, WARN = DiagnosticStatus.OK, DiagnosticStatus.WARN
        self.assertGreater(len(self.make_plan(pose(-60.0, 0.0), pose(60.0, 0.0)).poses), 1)
        status = self.wait_for_status("planning", lambda s: s.level == OK and s.message.startswith("last plan ok"))
        self.assertIn("path of", status.message)
        self.assertGreater(float({v.key: v.value for v in status.values}["last planning time (ms)"]), 0.0)
        self.wait_for_status("goal", lambda s: s.level == OK and "from make_plan" in s.message)

        pub = rospy.Publisher("move_base_simple/goal", PoseStamped, queue_size=1)
        status = self.wait_for_status("planning", lambda s: s.level == WARN, lambda: pub.publish(pose(500.0, 0.0)))
        self.assertTrue(status.message.startswith("last plan failed"), status.message)
        self.assertIn("outside the cost map", status.message)
        self.wait_for_status("goal", lambda s: s.level == OK and "from move_base_simple/goal" in s.message)

        self.assertGreater(len(self.make_plan(pose(-60.0, 0.0), pose(60.0, 0.0)).poses), 1)
        self.wait_for_status("planning", lambda s: s.level == OK and s.message.startswith("last plan ok"))
        self.wait_for_status("robot pose", lambda s: s.level == OK and s.message == "static transform")
        self.wait_for_status("global_costmap", lambda s: s.level == OK and s.message.startswith("published"))
        self.wait_for_status("local_costmap", lambda s: s.level == OK and s.message.startswith("published"))


if __name__ == "__main__":
    rostest.rosrun("dem_global_planner", "global_planner", GlobalPlannerTest)
