"""planner_reasons on a real bag written here: the share of the local planner's diagnostics per state and reason."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "planner_reasons"


def write_bag(path: Path, samples: list[tuple[str, str, str]]) -> None:
    rosbag = pytest.importorskip("rosbag")
    import rospy
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    with rosbag.Bag(str(path), "w") as bag:
        for k, (state, reason, limit) in enumerate(samples):
            other = DiagnosticStatus(name="sim: simulator", values=[KeyValue("state", "RUNNING")])
            st = DiagnosticStatus(name="local_planner: local planner", values=[
                KeyValue("state", state), KeyValue("reason", reason), KeyValue("speed limit (m/s)", limit),
                KeyValue("lethal cells", str(100 + k))])
            bag.write("/diagnostics", DiagnosticArray(status=[other, st]), rospy.Time(1 + k))


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True, timeout=120)


def test_shares_per_state_and_reason_with_their_mean_speed_limit(tmp_path):
    samples = [("OK", "", "0.9")] * 5 + [("OK", "approaching to observe (approach_standoff_m 1 m): no way", "0.4")] * 3 \
        + [("NO_PATH", "none of the 100 traversable goals is reachable", "0")] * 2
    write_bag(tmp_path / "t.bag", samples)
    r = run(str(tmp_path / "t.bag"))
    assert r.returncode == 0, r.stderr
    lines = [ln.split() for ln in r.stderr.splitlines() + r.stdout.splitlines() if "%" in ln]
    got = {(ln[2], ln[3]): (float(ln[0]), float(ln[-2])) for ln in lines}
    assert got[("OK", "-")] == (50.0, 0.9)
    assert got[("OK", "approaching")] == (30.0, 0.4)
    assert got[("NO_PATH", "none")] == (20.0, 0.0)


def test_a_bag_without_the_status_or_no_bag_exits_2(tmp_path):
    rosbag = pytest.importorskip("rosbag")
    with rosbag.Bag(str(tmp_path / "empty.bag"), "w"):
        pass
    r = run(str(tmp_path / "empty.bag"))
    assert r.returncode == 2 and "holds no 'local_planner: local planner' status" in r.stderr
    r = run(str(tmp_path / "absent.bag"))
    assert r.returncode == 2 and "absent.bag" in r.stderr


def test_timeline_prints_every_sample_with_its_time_state_and_lethal_cells(tmp_path):
    write_bag(tmp_path / "t.bag", [("OK", "", "0.9"), ("NO_PATH", "none of the 99 goals is reachable", "0")])
    r = run(str(tmp_path / "t.bag"), "--timeline")
    assert r.returncode == 0, r.stderr
    lines = [ln for ln in (r.stderr + r.stdout).splitlines() if "lethal cells" in ln]
    assert [(row[0], row[2], row[5]) for row in map(str.split, lines)] == [("1.00", "OK", "100"),
                                                                          ("2.00", "NO_PATH", "101")]
    assert lines[1].endswith("none of the 99 goals is reachable")   # the reason in full
