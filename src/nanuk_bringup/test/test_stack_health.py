"""stack_health's table, without ROS: the newest status per name, worst first, STALE when old, exit rules."""
import importlib.machinery
import importlib.util
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "stack_health"


def load():
    loader = importlib.machinery.SourceFileLoader("stack_health", str(SCRIPT))
    spec = importlib.util.spec_from_loader("stack_health", loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


sh = load()


def array(*statuses):
    return DiagnosticArray(status=[DiagnosticStatus(level=lv, name=n, message=m, values=[KeyValue("k", n)])
                                   for lv, n, m in statuses])


def test_newest_status_per_name_worst_first_and_stale():
    arrays = [(1.0, array((0, "sim: simulation", "running"), (2, "path_adjuster: command mux", "STALE: odom"))),
              (2.0, array((0, "path_adjuster: command mux", "ADJUST"))),
              (9.0, array((1, "local_corrector: local corrector", "AVOID"), (0, "sim: simulation", "running")))]
    table = sh.rows(sh.latest_by_name(arrays), now=10.0, stale_s=2.5)
    # the adjuster's newest (t 2, OK) is 8 s old: STALE, listed first; then WARN, then OK
    assert [(r[0], r[1]) for r in table] == [(3, "path_adjuster: command mux"),
                                            (1, "local_corrector: local corrector"), (0, "sim: simulation")]
    assert table[0][2] == "ADJUST"
    text = sh.format_rows(table, values=True)
    assert text.splitlines()[0].startswith("STALE") and "k: sim: simulation" in text
    assert text.splitlines()[-1] == "OK 1, WARN 1, ERROR 0, STALE 1 (3 statuses)"


def test_bad_arguments_exit_2():
    with pytest.raises(SystemExit) as e:
        sh.parse_args(["--duration", "0"])
    assert e.value.code == 2
