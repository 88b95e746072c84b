"""Lock-step with a deliberately slowed node, end to end: the real sim_node under a real roscore (its own,
on a free port) and test/ros/lockstep_slow_controller, a controller that sleeps before answering each cloud
(run by `rostest --reuse-master nanuk_sim lockstep_slow_node.test`). Its decision acts on the vehicle within
the same sim-time latency whatever its delay, and /clock waits for it (the checks are in the controller)."""
from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import tempfile
import time

import pytest


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


# the simulator's default /clock (every physics step) and sim_stack.launch's (20 Hz + every odom and scan)
CLOCKS = {"default_100hz": [], "sim_stack_20hz_and_outputs": ["clock_rate_hz:=20.0", "clock_on_outputs:=true"]}


@pytest.mark.parametrize("clock", sorted(CLOCKS))
def test_a_slowed_node_decides_within_the_same_sim_time_latency(clock):
    if shutil.which("rostest") is None or shutil.which("roscore") is None:
        pytest.skip("rostest / roscore not on PATH: source devel/setup.bash of a built workspace")
    if subprocess.run(["rospack", "find", "nanuk_sim"], capture_output=True).returncode != 0:
        pytest.skip("rospack does not find nanuk_sim: source devel/setup.bash of a built workspace")
    port = free_port()
    home = tempfile.mkdtemp(prefix="lockstep_slow_")
    env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}", ROS_IP="127.0.0.1", ROS_HOME=home,
               ROS_LOG_DIR=os.path.join(home, "log"))
    env.pop("ROS_HOSTNAME", None)
    core = subprocess.Popen(["roscore", "-p", str(port)], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        for _ in range(600):   # the master answers (polling the port; wall time is not asserted)
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", port)) == 0:
                    break
            time.sleep(0.1)
        r = subprocess.run(["rostest", "--reuse-master", "nanuk_sim", "lockstep_slow_node.test", *CLOCKS[clock]], env=env,
                           capture_output=True, text=True, timeout=600)
    finally:
        os.killpg(core.pid, signal.SIGINT)
        try:
            core.wait(20)
        except subprocess.TimeoutExpired:
            os.killpg(core.pid, signal.SIGKILL)
    out = r.stdout + r.stderr
    assert r.returncode == 0 and "RESULT: SUCCESS" in out, f"rostest lockstep_slow_node.test failed:\n{out[-6000:]}"
