"""ROS 1 has no authentication: the tests' and the evaluation's masters and nodes listen on loopback only."""
import os
import subprocess
import time

import psutil
import pytest

from nanuk_evaluation.evaluation import free_port, trial_env


def listening_addresses(pid: int) -> set:
    """IP addresses the process and its children listen on (TCP)."""
    procs = [psutil.Process(pid)] + psutil.Process(pid).children(recursive=True)
    return {c.laddr.ip for p in procs for c in p.connections(kind="tcp") if c.status == psutil.CONN_LISTEN}


def test_run_tests_binds_to_loopback():
    if "ROS_IP" not in os.environ:
        pytest.skip("not under scripts/run_tests (it exports ROS_IP=127.0.0.1)")
    assert os.environ["ROS_IP"] == "127.0.0.1" and "ROS_HOSTNAME" not in os.environ


def test_trial_master_listens_on_loopback_only(tmp_path):
    port = free_port()
    env = trial_env(tmp_path, port)
    core = subprocess.Popen(["roscore", "-p", str(port)], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline, addresses = time.monotonic() + 30.0, set()
        while time.monotonic() < deadline and not addresses:   # the master and rosout, once they listen
            time.sleep(0.5)
            addresses = listening_addresses(core.pid)
        assert addresses, "roscore never listened"
        assert addresses <= {"127.0.0.1"}, f"a trial's master listens beyond loopback: {addresses}"
    finally:
        os.killpg(core.pid, 15)
        core.wait(20)
