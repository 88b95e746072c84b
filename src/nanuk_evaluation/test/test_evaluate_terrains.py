"""scripts/evaluate --terrains: every kind and family by name, `all` for every one of them, bad names refused
with the list to choose from (no trial is run)."""
from importlib.machinery import SourceFileLoader
from importlib.util import module_from_spec, spec_from_loader
from pathlib import Path

import pytest

from nanuk_sim.procedural import FAMILIES, KINDS

SCRIPT = Path(__file__).resolve().parents[3] / "scripts" / "evaluate"


@pytest.fixture(scope="module")
def evaluate():
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("NANUK_EVAL_ENV", "1")   # the workspace is sourced: no re-exec under devel/setup.bash
        loader = SourceFileLoader("evaluate_script", str(SCRIPT))
        mod = module_from_spec(spec_from_loader("evaluate_script", loader))
        loader.exec_module(mod)
    return mod


def test_every_family_is_a_terrain(evaluate):
    assert evaluate.terrain_kinds(",".join(FAMILIES)) == list(FAMILIES)
    assert evaluate.terrain_kinds("dead_end, pits,,dead_end") == ["dead_end", "pits"]


def test_all_means_every_kind(evaluate):
    assert evaluate.terrain_kinds("all") == list(KINDS)
    assert evaluate.terrain_kinds("steps,all") == ["steps"] + [k for k in KINDS if k != "steps"]


def test_unknown_terrain_is_refused_with_the_choices(evaluate):
    with pytest.raises(evaluate.BadInput, match="unknown terrain kind.*'hills'.*side_slope.*or all"):
        evaluate.terrain_kinds("pits,hills")


def test_trial_specs_cover_the_families_for_every_method(evaluate, tmp_path):
    a = evaluate.parse_args(["--terrains", "all", "--seeds", "2", "--methods", "baseline,paper,fused",
                             "--out", str(tmp_path)])
    specs = evaluate.trial_specs(a)
    assert len(specs) == len(KINDS) * 2 * 3
    assert {s.terrain for s in specs} == set(KINDS) and {s.method for s in specs} == {"baseline", "paper", "fused"}


def test_a_local_planner_config_reaches_the_launch_and_a_bad_one_is_refused(evaluate, tmp_path):
    from nanuk_evaluation import evaluation as ev
    from nanuk_sim.procedural import generate
    good = tmp_path / "planner.yaml"
    good.write_text("no_route_confirm_s: 10.0\n")
    evaluate.check_planner_config(good)
    for bad, text in (("empty.yaml", ""), ("list.yaml", "- 1\n"), ("broken.yaml", "a: [\n")):
        (tmp_path / bad).write_text(text)
        with pytest.raises(evaluate.BadInput, match="local-planner-config"):
            evaluate.check_planner_config(tmp_path / bad)
    with pytest.raises(evaluate.BadInput, match="local-planner-config"):
        evaluate.check_planner_config(tmp_path / "absent.yaml")
    spec = ev.TrialSpec("flat", 0, "fused")
    terrain = generate("flat", 0, ev.RunParams().course)
    cmd = ev.launch_command(spec, terrain, None, 11311, ev.RunParams(local_planner_config=str(good)))
    assert f"local_planner_config:={good}" in cmd
    assert not any(c.startswith("local_planner_config:=") for c in ev.launch_command(spec, terrain, None, 11311,
                                                                                       ev.RunParams()))



def test_the_bags_cloud_rate_reaches_the_run_and_a_bad_one_is_refused(evaluate, tmp_path):
    a = evaluate.parse_args(["--terrains", "narrow", "--bag-cloud-rate", "10", "--out", str(tmp_path)])
    assert evaluate.rp_from_args(a).bag_cloud_rate_hz == 10.0
    assert evaluate.rp_from_args(evaluate.parse_args(["--out", str(tmp_path)])).bag_cloud_rate_hz == 2.0
    for bad in ("0", "-1", "500"):
        a = evaluate.parse_args(["--bag-cloud-rate", bad, "--out", str(tmp_path)])
        with pytest.raises(evaluate.BadInput, match="--bag-cloud-rate"):
            evaluate.check_launch(a)
