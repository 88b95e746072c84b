"""One ROS master reused by a runner's consecutive trials (evaluation.ReusedMaster, issue 23): after a trial
the master holds nothing of it (no registration, no parameter, no latched message, none of its nodes known,
whether they exited or were killed), a master that is not clean is reported, and consecutive real trials on
one master run as trials on fresh masters do. Real rosmaster, real rospy and roscpp nodes, real trials."""
from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
import xmlrpc.client
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
pytestmark = pytest.mark.skipif(shutil.which("rosmaster") is None or not (ROOT / "devel" / "setup.bash").exists(),
                                reason="needs the built, sourced workspace (rosmaster on PATH)")

# A rospy node that leaves a bit of everything on the master: a latched publication, a subscription, a service,
# parameter subscriptions (get_param_cached of a parameter that is set and of the unset ones rospy's logging and
# diagnostic_updater read), a parameter.
NODE = textwrap.dedent("""
    import rospy
    from std_msgs.msg import String
    from std_srvs.srv import Trigger, TriggerResponse
    rospy.init_node("leaver")
    rospy.set_param("~left", 1)
    rospy.get_param_cached("~left")
    try:
        rospy.get_param_cached("~diagnostic_period")   # unset: diagnostic_updater's read
    except KeyError:
        pass
    pub = rospy.Publisher("latched", String, queue_size=1, latch=True)
    pub.publish(String("from the last trial"))
    rospy.Subscriber("input", String, lambda m: None)
    rospy.Service("poke", Trigger, lambda r: TriggerResponse(True, ""))
    rospy.loginfo("leaver: up")   # rospy's log handler: get_param_cached of /rosout_disable_topics_generation
    print("ready", flush=True)
    rospy.spin()
""")


@pytest.fixture
def master(tmp_path):
    from nanuk_evaluation.evaluation import ReusedMaster
    m = ReusedMaster(tmp_path / "master_log")
    yield m
    m.close()


def _env(master) -> dict:
    env = dict(os.environ, ROS_MASTER_URI=master.uri, ROS_IP="127.0.0.1")
    env.pop("ROS_HOSTNAME", None)
    return env


def _start_leaver(master, tmp_path: Path) -> subprocess.Popen:
    script = tmp_path / "leaver.py"
    script.write_text(NODE)
    proc = subprocess.Popen([sys.executable, str(script)], env=_env(master), stdout=subprocess.PIPE, text=True,
                            start_new_session=True)
    while (line := proc.stdout.readline()) and line.strip() != "ready":   # rospy logs to stdout too
        pass
    assert line.strip() == "ready"
    return proc


def _latched_message(master, timeout_s: float) -> str | None:
    """What a new subscriber of /latched receives within timeout_s (None: nothing)."""
    code = textwrap.dedent(f"""
        import rospy
        from std_msgs.msg import String
        rospy.init_node("probe", anonymous=True)
        try:
            print(rospy.wait_for_message("latched", String, timeout={timeout_s}).data)
        except rospy.ROSException:
            print("<none>")
    """)
    out = subprocess.run([sys.executable, "-c", code], env=_env(master), capture_output=True, text=True, timeout=300)
    text = out.stdout.strip().splitlines()[-1]
    return None if text == "<none>" else text


@pytest.mark.parametrize("how", ["killed", "exited"])
def test_clean_leaves_nothing_of_killed_or_exited_nodes(master, tmp_path, how):
    from nanuk_evaluation.evaluation import system_state
    leaver = _start_leaver(master, tmp_path)
    relay = subprocess.Popen(["rosrun", "topic_tools", "relay", "input", "output", "__name:=relay"], env=_env(master),
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    m = xmlrpc.client.ServerProxy(master.uri)
    m.setParam("/t", "/use_sim_time", True)
    m.setParam("/t", "/sim/sync/topics", ["a", "b"])
    t_end = time.monotonic() + 20.0
    while time.monotonic() < t_end and m.lookupNode("/t", "/relay")[0] != 1:
        time.sleep(0.1)
    assert _latched_message(master, 5.0) == "from the last trial"   # the probe works: latching is there to lose
    master.watch()
    assert {"/leaver", "/relay"} <= master.seen
    sig = signal.SIGKILL if how == "killed" else signal.SIGINT   # SIGKILL: no unregistration at all
    for p in (leaver, relay):
        os.killpg(p.pid, sig)
        p.wait(20)
    pid = master.pid
    assert master.clean() == ""
    assert master.pid == pid and master.alive(), "clean() must keep the same master"
    assert not any(system_state(master.uri)), "registrations left on the master"
    assert m.getParamNames("/t")[2] == [], "parameters left on the master"
    for node in ("/leaver", "/relay"):
        assert m.lookupNode("/t", node)[0] == -1, f"{node} still known to the master"
    assert _latched_message(master, 1.5) is None, "a new trial's subscriber got the last trial's latched message"


def test_clean_reports_what_it_could_not_remove(master):
    # A parameter subscription on a key nobody set, of a node clean() cannot know the keys of: the master
    # must then be replaced, so clean() has to say so.
    m = xmlrpc.client.ServerProxy(master.uri)
    m.subscribeParam("/stranger", "http://127.0.0.1:9/", "/some/unset_key")
    master.seen.add("/stranger")
    assert "/stranger" in master.clean()


def test_clean_unsubscribes_a_nodelets_diagnostic_period_under_the_nodelets_name(master):
    # A nodelet manager's diagnostic_updater reads the unset <nodelet>/diagnostic_period: the key is under the
    # nodelet's name (a namespace of its topics), not the manager's; left subscribed, the manager stays known.
    m = xmlrpc.client.ServerProxy(master.uri)
    api = "http://127.0.0.1:9/"
    m.registerPublisher("/manager", "/planner/state", "std_msgs/String", api)
    m.subscribeParam("/manager", api, "/planner/diagnostic_period")
    master.watch()
    m.unregisterPublisher("/manager", "/planner/state", api)   # the manager exited without unsubscribing
    assert master.clean() == ""
    assert m.lookupNode("/t", "/manager")[0] == -1, "the manager is still known to the master"


def test_graph_namespaces():
    from nanuk_evaluation.evaluation import graph_namespaces
    state = [[["/a/b/c", ["/n"]], ["/top", ["/n"]]], [], [["/srv/set_parameters", ["/m"]]]]
    assert graph_namespaces(state) == {"/a", "/a/b", "/srv"}
    assert graph_namespaces(None) == set()


def test_the_master_listens_on_loopback_only(master):
    import psutil
    addrs = {c.laddr.ip for c in psutil.Process(master.pid).connections(kind="tcp") if c.status == psutil.CONN_LISTEN}
    assert addrs == {"127.0.0.1"}, addrs


def test_consecutive_trials_share_one_clean_master_and_reach_the_goal(tmp_path):
    from nanuk_evaluation import evaluation as ev
    from nanuk_sim.procedural import CourseParams
    rp = ev.RunParams(course=CourseParams(course_length_m=8.0), time_limit_s=40.0, wall_timeout_s=300.0)
    if not ev.reuse_master_enabled(rp):
        pytest.skip(f"${ev.REUSE_MASTER_ENV} turns reuse off here")
    rows, masters = [], []
    try:
        for seed in (0, 1):
            rows.append(ev.run_trial(ev.TrialSpec("flat", seed, "baseline"), tmp_path / f"t{seed}", rp))
            masters.append(ev.thread_master().pid)
        fresh = ev.run_trial(ev.TrialSpec("flat", 1, "baseline"), tmp_path / "fresh",
                             ev.RunParams(course=rp.course, time_limit_s=40.0, wall_timeout_s=300.0, reuse_master=False))
    finally:
        ev.close_masters()
    for row in (*rows, fresh):
        assert row["status"] == "ok", row.get("error")
        assert row["reached_goal"] and row["end"] == "goal"
    assert masters[0] == masters[1], "the second trial did not run on the first one's master (it was not clean)"
    # the same seed on a reused and on a fresh master: the same drive within the lock-step's margin, timed from
    # the global path's arrival (on a loaded machine it came 10 s of sim time late before the simulator waited
    # for it, ~start_after_messages: a start-up race of either master, not the master's)
    drive = [row["time_to_goal_s"] - _path_time(tmp_path / name) for row, name in ((rows[1], "t1"), (fresh, "fresh"))]
    assert abs(drive[0] - drive[1]) < 0.5, _drive_log(tmp_path / "t1") + _drive_log(tmp_path / "fresh")
    # (the baseline's follower is not lock-stepped to a planner: its commands land within the 0.02 s margin, and
    # over the 7 m drive that moved the path by 0.108 m once in the full suite, 2026-12-25; a missed start or TF
    # moves it by metres)
    assert abs(rows[1]["path_length_m"] - fresh["path_length_m"]) < 0.2


def _path_time(trial_dir) -> float:
    """Sim time (s) of the trial's first global path, from straight_path_publisher's line in its launch log."""
    import re
    for line in (trial_dir / "launch.log").read_text(errors="replace").splitlines():
        m = re.search(r"\[[\d.]+, ([\d.]+)\]: straight_path_publisher: global_path", line)
        if m:
            return float(m.group(1))
    raise AssertionError(f"no global path in {trial_dir}/launch.log")


def _drive_log(trial_dir) -> str:
    """The lines of a trial's launch log that tell when its vehicle stood (mode changes, lock-step, stale inputs)."""
    keys = ("lockstep", "lock-step", "mode", "stale", "global_path", "GOAL", "RESET", "no TF")
    lines = (trial_dir / "launch.log").read_text(errors="replace").splitlines()
    return f"\n--- {trial_dir.name}:\n" + "\n".join(ln for ln in lines if any(k in ln for k in keys))
