"""ROS 1 has no authentication: the tests' and the evaluation's masters and nodes listen on loopback only."""
import os
import subprocess
import time

import psutil
import pytest

from nanuk_evaluation.evaluation import free_port, trial_env


def listening(pid: int) -> dict:
    """name of each process (the given one and its children) -> the IP addresses it listens on (TCP)."""
    procs = [psutil.Process(pid)] + psutil.Process(pid).children(recursive=True)
    return {" ".join(p.cmdline()[:2]): {c.laddr.ip for c in p.connections(kind="tcp") if c.status == psutil.CONN_LISTEN}
            for p in procs}


def test_run_tests_binds_to_loopback():
    if "ROS_IP" not in os.environ:
        pytest.skip("not under scripts/run_tests (it exports ROS_IP=127.0.0.1)")
    assert os.environ["ROS_IP"] == "127.0.0.1" and "ROS_HOSTNAME" not in os.environ


def test_trial_master_listens_on_loopback_only(tmp_path):
    # The master (rosmaster, rospy) and roslaunch's server bind to ROS_IP; roscpp nodes (rosout, nodelets, the
    # planner) bind every interface whatever ROS_IP says, which is why the README asks for a firewall on a robot.
    port = free_port()
    env = trial_env(tmp_path, port)
    core = subprocess.Popen(["roscore", "-p", str(port)], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline, master = time.monotonic() + 30.0, set()
        while time.monotonic() < deadline and not master:
            time.sleep(0.5)
            master = set().union(*[a for name, a in listening(core.pid).items() if "rosmaster" in name] or [set()])
        assert master, "rosmaster never listened"
        assert master == {"127.0.0.1"}, f"a trial's master listens beyond loopback: {master}"
        python = set().union(*[a for name, a in listening(core.pid).items() if "python" in name])
        assert python <= {"127.0.0.1"}, f"roscore's Python processes listen beyond loopback: {python}"
    finally:
        os.killpg(core.pid, 15)
        core.wait(20)
