"""A trial whose ROS master loses its port (another process bound it between free_port() and roslaunch)
is started again on another port instead of being recorded as failed: seen when two evaluations ran side
by side (roslaunch: 'method "hasParam" is not supported', another XML-RPC server answered)."""
from __future__ import annotations

import shutil
import threading
from pathlib import Path
from xmlrpc.server import SimpleXMLRPCServer

import pytest

ROOT = Path(__file__).resolve().parent.parent
pytestmark = pytest.mark.skipif(shutil.which("roslaunch") is None or not (ROOT / "devel" / "setup.bash").exists(),
                                reason="needs the built, sourced workspace (roslaunch on PATH)")


@pytest.mark.parametrize("reuse_master", [False, True])   # roslaunch's own master; a runner's reused master
def test_a_trial_whose_master_port_is_taken_runs_on_another_port(tmp_path, monkeypatch, reuse_master):
    from nanuk_evaluation import evaluation
    from nanuk_sim.procedural import CourseParams

    squatter = SimpleXMLRPCServer(("127.0.0.1", 0), logRequests=False, allow_none=True)   # not a ROS master
    threading.Thread(target=squatter.serve_forever, daemon=True).start()
    ports = [squatter.server_address[1]]
    real_free_port = evaluation.free_port

    def free_port() -> int:
        ports.append(real_free_port())
        return ports[-2] if len(ports) == 2 else ports[-1]
    monkeypatch.setattr(evaluation, "free_port", free_port)
    rp = evaluation.RunParams(course=CourseParams(course_length_m=8.0), time_limit_s=40.0, wall_timeout_s=300.0,
                              reuse_master=reuse_master)
    try:
        row = evaluation.run_trial(evaluation.TrialSpec("flat", 0, "baseline"), tmp_path / "trial", rp)
    finally:
        squatter.shutdown()
        evaluation.close_masters()
    assert row["status"] == "ok", row.get("error")
    assert row["reached_goal"]
    assert len(ports) >= 3, "the first start on the taken port did not fail, so nothing was tested"
