"""TerrainMap.cleared_near through the Python binding (what replay_terrain_map --cleared-within counts), on the
real core: the cells rays cleared since a stamp, within a radius, apart from obstacle returns."""
from __future__ import annotations

import numpy as np
import pytest

core = pytest.importorskip("terrain_local_planner.core", reason="build the workspace (terrain_local_planner_py)")


def test_cleared_near_counts_the_cells_rays_cleared_within_the_radius_and_apart_from_obstacles():
    m = core.TerrainMap()
    sensor = [0.0, 0.0, 0.7]
    m.move_to(0.0, 0.0)
    ground = np.array([[x, y, 0.0] for y in (-0.95, 1.05) for x in np.arange(0.55, 3.9, 0.1)], np.float32)
    wall = np.array([[3.95, -0.75, 0.1], [3.95, -0.75, 0.6]], np.float32)   # hit in every scan: stays
    gone = np.array([[3.95, -0.95, 0.1], [3.95, -0.95, 0.6], [3.95, 1.05, 0.1], [3.95, 1.05, 0.6]], np.float32)
    m.update(ground, np.vstack([gone, wall]), sensor, 0.0)
    beyond = np.array([[4.05, -0.95, 0.0], [4.05, 1.05, 0.0]], np.float32)   # the ground beyond: they have gone
    counts = []
    for k in range(1, 4):   # clear_after_scans (3) updates
        m.update(beyond, wall, sensor, 0.1 * k)
        counts.append(m.cleared_near(0.0, 0.0, 6.0, 0.1 * k))
    assert counts == [0, 0, 2]                                   # both cleared on the third update, 4.1 m away
    assert m.cleared_near(0.0, 0.0, 3.0, 0.3) == 0               # not within 3 m
    assert m.cleared_near(0.0, 0.0, 6.0, 0.35) == 0              # nothing since
    assert m.cleared_near(0.0, 0.0, 6.0, 0.3, apart_m=0.3) == 1  # the one 0.2 m from the wall's returns is no motion
    assert m.cleared_near(0.0, 0.0, 6.0, 0.3, min_rise_m=0.6) == 2   # they rose 0.6 m above the rays' ends
    assert m.cleared_near(0.0, 0.0, 6.0, 0.3, min_rise_m=0.61) == 0


def _replay_module() -> dict:
    import runpy
    from pathlib import Path
    return runpy.run_path(str(Path(__file__).resolve().parents[1] / "scripts" / "replay_terrain_map"),
                          run_name="replay_terrain_map_test")


def test_config_gives_the_cores_the_fields_the_planners_yaml_sets_and_nothing_else():
    from pathlib import Path
    mod = _replay_module()
    config = mod["read_config"](str(Path(__file__).resolve().parents[1] / "config" / "local_planner.yaml"))
    assert "map_rate_hz" in config and "odom_frame" not in config   # scalars only; names are no scalars
    map_fields = mod["fields_of"](core.TerrainMap, config)
    trav_fields = mod["fields_of"](core.Traversability, config)
    assert "resolution_m" in map_fields and "max_step_m" in trav_fields and "hole_island_max_m2" in trav_fields
    assert "map_rate_hz" not in map_fields and "map_rate_hz" not in trav_fields   # the wrapper's, not a core's
    core.TerrainMap(**map_fields)
    core.Traversability(**trav_fields)
    with pytest.raises(ValueError, match="--config /no/such.yaml"):
        mod["read_config"]("/no/such.yaml")


def _write_bag(path, wall: bool, map_odom_yaw: float) -> None:
    """Ten scans from a robot standing at the odom origin on flat ground (base_link 0.165 m up), with a wall
    across the whole map 4 m east or none; a global path due east in map; map -> odom turned by map_odom_yaw."""
    import math

    import rosbag
    import rospy
    from geometry_msgs.msg import PoseStamped, TransformStamped
    from nav_msgs.msg import Path
    from sensor_msgs import point_cloud2
    from std_msgs.msg import Header
    from tf2_msgs.msg import TFMessage
    ground = np.array([[x, y, -0.165] for x in np.arange(-2, 12, 0.1) for y in np.arange(-6, 6, 0.1)
                       if not (wall and x > 3.95)], np.float32)
    faces = [[4.0, y, z] for y in np.arange(-15, 15, 0.05) for z in (-0.1, 0.2, 0.5)] if wall else []
    obstacles = np.array(faces, np.float32).reshape(-1, 3)
    global_path = Path()
    global_path.header.frame_id = "map"
    for x in np.arange(0.5, 25, 0.5):
        pose = PoseStamped()
        pose.pose.position.x, pose.pose.orientation.w = x, 1.0
        global_path.poses.append(pose)
    with rosbag.Bag(str(path), "w") as bag:
        for k in range(10):
            t = rospy.Time.from_sec(0.1 * (k + 1))
            tf = TFMessage()
            for parent, child, z, yaw in (("odom", "base_link", 0.165, 0.0), ("map", "odom", 0.0, map_odom_yaw)):
                tr = TransformStamped()
                tr.header.stamp, tr.header.frame_id, tr.child_frame_id = t, parent, child
                tr.transform.translation.z = z
                tr.transform.rotation.z, tr.transform.rotation.w = math.sin(yaw / 2), math.cos(yaw / 2)
                tf.transforms.append(tr)
            bag.write("/tf", tf, t)
            if k == 0:
                global_path.header.stamp = t
                bag.write("/global_path", global_path, t)
            header = Header(stamp=t, frame_id="base_link")
            bag.write("/bag/ground_points", point_cloud2.create_cloud_xyz32(header, ground), t)
            bag.write("/bag/obstacle_points", point_cloud2.create_cloud_xyz32(header, obstacles), t)


@pytest.mark.parametrize("wall,yaw,expect", [(False, 0.0, "plan OK 1.00 m/s: -"),
                                             (True, 0.0, "none of the 100 traversable goals is reachable"),
                                             (True, -np.pi / 2, "plan OK 1.00 m/s: -")])
def test_plan_runs_the_local_planner_on_the_replayed_map_to_the_bags_global_path(tmp_path, caplog, wall, yaw, expect):
    """--plan: open ground, a plan at full speed; a wall across the map, no way east; the same wall with map ->
    odom turned by -90 deg, the global path runs north in odom and the plan is free again (the TF is applied)."""
    pytest.importorskip("rosbag", reason="source devel/setup.bash (rosbag)")
    from pathlib import Path
    bag = tmp_path / "trial.bag"
    _write_bag(bag, wall, yaw)
    mod = _replay_module()
    config = str(Path(__file__).resolve().parents[1] / "config" / "local_planner.yaml")
    with caplog.at_level("INFO", logger="replay_terrain_map"):
        assert mod["main"]([str(bag), "--config", config, "--every-s", "0.5", "--plan", "--picture", "0,0,3"]) == 0
    lines = [r.getMessage() for r in caplog.records if r.name == "replay_terrain_map"]
    plans = [line for line in lines if " plan " in line]
    assert len(plans) == 3 and all(expect in line for line in plans), "\n".join(plans)
    state = "OK" if expect.startswith("plan OK") else plans[0].split(" plan ")[1].split()[0]
    assert lines[-1] == f"plans at the 3 prints: {state} 3", lines[-1]
    if expect.startswith("plan OK"):
        assert any("*" in line for line in lines), "the picture does not draw the path"


def test_plan_without_a_global_path_in_the_bag_is_refused(tmp_path, capsys):
    pytest.importorskip("rosbag", reason="source devel/setup.bash (rosbag)")
    import rosbag
    bag = tmp_path / "trial.bag"
    _write_bag(bag, False, 0.0)
    stripped = tmp_path / "no_path.bag"
    with rosbag.Bag(str(bag)) as src, rosbag.Bag(str(stripped), "w") as dst:
        for topic, m, t in src.read_messages():
            if topic != "/global_path":
                dst.write(topic, m, t)
    assert _replay_module()["main"]([str(stripped), "--plan"]) == 2
    assert "no /global_path" in capsys.readouterr().err


def test_heights_prints_each_cells_ground_lowest_obstacle_return_bound_and_count(tmp_path, caplog, capsys):
    """--heights: round the wall 4 m east, the ground cells west of it read 0 cm (the picture's median ground) and
    hold whole scans' worth of returns (ten scans of the same points), the wall's cells their lowest return 6.5 cm
    up (base_link -0.1 m) and no ground return; without --picture it is refused."""
    pytest.importorskip("rosbag", reason="source devel/setup.bash (rosbag)")
    bag = tmp_path / "trial.bag"
    _write_bag(bag, True, 0.0)
    mod = _replay_module()
    with caplog.at_level("INFO", logger="replay_terrain_map"):
        assert mod["main"]([str(bag), "--every-s", "5", "--picture", "3.85,0.05,0.2", "--heights"]) == 0
    text = [r.getMessage() for r in caplog.records if r.name == "replay_terrain_map"][-1]
    block = text.split("ground (cm from ")[1].splitlines()
    assert block[0].startswith("0.000 m)") and "lowest obstacle return (cm)" in block[0] and "ground returns" in block[0]
    n = 5   # cells per row: 0.4 m at 0.1 m; four blocks of 4 characters a cell, 3 spaces apart
    rows = [[line[k * (4 * n + 3) + 4 * j:k * (4 * n + 3) + 4 * j + 4].strip() for j in range(n)] for line in block[1:]
            for k in range(4)]
    rows = [rows[i:i + 4] for i in range(0, len(rows), 4)]
    assert len(rows) == 5 and all(len(line) == 4 * (4 * n + 3) - 3 for line in block[1:]), block
    for ground, lowest, _bound, count in rows:   # columns x 3.65 .. 4.05: ground up to 3.95, the wall at 4.0
        assert set(ground[:-1]) <= {"0", "."} and ground[-1] == ".", ground
        assert set(lowest[:-1]) == {"."} and lowest[-1] in ("6", "7"), lowest
        assert all(int(n) % 10 == 0 for n in count) and count[-1] == "0", count
    assert sum(int(n) for _g, _l, _b, count in rows for n in count) >= 10 and "0" in sum((r[0] for r in rows), [])
    assert mod["main"]([str(bag), "--heights"]) == 2
    assert "--heights draws the cells of --picture" in capsys.readouterr().err
