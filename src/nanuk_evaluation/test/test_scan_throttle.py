"""scan_throttle passes the same scans on every topic (a trial bag's ground / obstacle pairs share their stamps),
where independent topic_tools throttles drift apart. Real rosmaster, the real node, real rospy publishers."""
from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
pytestmark = pytest.mark.skipif(shutil.which("rosmaster") is None or not (ROOT / "devel" / "setup.bash").exists(),
                                reason="needs the built, sourced workspace (rosmaster on PATH)")

# 10 Hz scans on two topics, stamped alike, each published with its own jitter (the obstacle cloud later, now and
# then by more than a period of the 2 Hz throttle's phase); prints the stamps that came back on bag/.
CLIENT = textwrap.dedent("""
    import random, time, rospy
    from sensor_msgs.msg import PointCloud2
    rospy.init_node("scans")
    got = {"ground_points": [], "obstacle_points": []}
    pubs = {t: rospy.Publisher(t, PointCloud2, queue_size=10) for t in got}
    subs = [rospy.Subscriber("bag/" + t, PointCloud2, lambda m, t=t: got[t].append(round(m.header.stamp.to_sec(), 3)))
            for t in got]
    t_end = time.monotonic() + 20.0
    while time.monotonic() < t_end and any(p.get_num_connections() == 0 for p in pubs.values()):
        time.sleep(0.05)
    time.sleep(1.0)
    rng = random.Random(0)
    for k in range(80):
        msg = PointCloud2()
        msg.header.stamp = rospy.Time.from_sec(100.0 + 0.1 * k)
        pubs["ground_points"].publish(msg)
        time.sleep(rng.uniform(0.0, 0.03))
        pubs["obstacle_points"].publish(msg)
        time.sleep(rng.uniform(0.0, 0.03))
    time.sleep(1.0)
    print("GROUND", got["ground_points"])
    print("OBSTACLE", got["obstacle_points"])
""")


def test_every_topic_passes_the_same_scans_at_the_rate(tmp_path):
    from nanuk_evaluation.evaluation import ReusedMaster
    master = ReusedMaster(tmp_path / "master_log")
    env = dict(os.environ, ROS_MASTER_URI=master.uri, ROS_IP="127.0.0.1")
    env.pop("ROS_HOSTNAME", None)
    node = subprocess.Popen(["rosrun", "nanuk_evaluation", "scan_throttle", "--rate-hz", "2", "ground_points",
                             "obstacle_points"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    try:
        script = tmp_path / "client.py"
        script.write_text(CLIENT)
        out = subprocess.run([sys.executable, str(script)], env=env, capture_output=True, text=True, timeout=120)
    finally:
        node.terminate()
        node.wait(10)
        master.close()
    lines = {ln.split(" ", 1)[0]: ast.literal_eval(ln.split(" ", 1)[1]) for ln in out.stdout.splitlines()
             if ln.startswith(("GROUND", "OBSTACLE"))}
    ground, obstacle = lines["GROUND"], lines["OBSTACLE"]
    # 8 s of scans at 2 Hz: one per 0.5 s slot of the stamps, the slot's first, on both topics alike
    assert ground == [round(100.0 + 0.5 * k, 3) for k in range(16)], out.stderr
    assert obstacle == ground


def test_a_rate_that_is_not_positive_is_refused():
    out = subprocess.run(["rosrun", "nanuk_evaluation", "scan_throttle", "--rate-hz", "0", "points"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "--rate-hz 0" in out.stderr
