"""The kill of a trial's processes (evaluation._kill_processes_on, what stop_launch(orderly=False) runs): every
process whose environment names the trial's master, in roslaunch's form (trailing slash: what it hands its
nodes) or trial_env's (none), and nothing else. Real processes, matched from /proc as in a trial."""
from __future__ import annotations

import os
import subprocess
import sys
import time


def _sleeper(uri: str) -> subprocess.Popen:
    env = dict(os.environ, ROS_MASTER_URI=uri)
    return subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)"], env=env)


def _dead(p: subprocess.Popen, wait_s: float = 10.0) -> bool:
    try:
        p.wait(wait_s)
        return True
    except subprocess.TimeoutExpired:
        return False


def test_every_process_of_the_master_is_killed_with_or_without_the_slash_and_no_other():
    from nanuk_evaluation import evaluation as ev
    port = 47000 + os.getpid() % 1000
    node = _sleeper(f"http://127.0.0.1:{port}/")          # a node, as roslaunch starts it
    launch = _sleeper(f"http://127.0.0.1:{port}")          # roslaunch itself (trial_env)
    kept = _sleeper(f"http://127.0.0.1:{port}")            # the reused master (KEEP)
    other = _sleeper(f"http://127.0.0.1:{port + 1}/")     # another trial's node
    try:
        time.sleep(0.2)   # the children have exec'd (their environ is readable)
        n = ev._kill_processes_on(f"http://127.0.0.1:{port}", keep=kept.pid)
        assert _dead(node), "a node with roslaunch's form of the master URI (trailing slash) survived"
        assert _dead(launch), "a process with trial_env's form of the master URI survived"
        assert n == 2
        assert kept.poll() is None, "the kept pid (a reused master) was killed"
        assert other.poll() is None, "a process of another master was killed"
    finally:
        for p in (node, launch, kept, other):
            if p.poll() is None:
                p.kill()
                p.wait()
