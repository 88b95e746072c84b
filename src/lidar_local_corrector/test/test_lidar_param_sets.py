"""The corrector's named parameter sets (config/sets/): every key is a real parameter, the sets differ
where they should, and the real robot's launch file never loads the simulator-tuned set."""
from __future__ import annotations

import itertools
import re
import subprocess
from pathlib import Path

import pytest
import yaml

from lidar_local_corrector import param_sets

CFG = Path(__file__).resolve().parents[1] / "cfg"
INCLUDE = Path(__file__).resolve().parents[1] / "include" / "lidar_local_corrector"


def known_keys(node: str) -> set[str]:
    """Every parameter a set may give: the common file's keys and the reconfigurable / struct ones."""
    common = set(yaml.safe_load((param_sets.CONFIG_DIR / f"{node}.yaml").read_text()))
    cfg = {"ground_segmentation": "GroundSegmentation.cfg", "local_corrector": "LocalCorrector.cfg"}[node]
    reconf = set(re.findall(r'\.add\("(\w+)"', (CFG / cfg).read_text()))
    headers = {"ground_segmentation": ["ground_segmenter.h"], "local_corrector": ["obstacle_steering.h"]}[node]
    fields = set()
    for h in headers:
        fields |= set(re.findall(r"^\s+\w[\w:<>, ]*\s(\w+) = ", (INCLUDE / h).read_text(), re.M))
    return common | reconf | fields


@pytest.mark.parametrize("node,name", list(itertools.product(param_sets.NODES, param_sets.SETS)))
def test_every_key_of_a_set_is_a_parameter_and_not_in_the_common_file(node, name):
    values = yaml.safe_load(param_sets.set_file(node, name).read_text())
    common = yaml.safe_load((param_sets.CONFIG_DIR / f"{node}.yaml").read_text())
    assert values, f"{name}/{node}.yaml is empty"
    assert not set(values) - known_keys(node), f"unknown keys in {name}/{node}.yaml"
    assert not set(values) & set(common), "a set value must not also be in the common file (one source)"


@pytest.mark.parametrize("node", param_sets.NODES)
def test_robot_and_sim_tuned_give_the_same_keys(node):
    robot = yaml.safe_load(param_sets.set_file(node, "robot").read_text())
    sim = yaml.safe_load(param_sets.set_file(node, "sim_tuned").read_text())
    assert set(robot) == set(sim)


def test_the_sets_differ_where_the_issue_says():
    assert param_sets.load("ground_segmentation", "paper")["mode"] == "paper"
    paper = param_sets.load("local_corrector", "paper")
    assert paper["memory_duration_s"] == 0 and paper["side_reset_time"] == 0 and not paper["clearance_width"]
    assert param_sets.load("local_corrector", "sim_tuned")["min_obstacle_height"] == 0.12
    assert param_sets.load("local_corrector", "robot")["min_obstacle_height"] != 0.12


def test_unknown_set_is_refused_with_the_choices():
    with pytest.raises(ValueError, match="paper, robot, sim_tuned"):
        param_sets.load("local_corrector", "tuned")


def dumped_params(package: str, launch: str, *args: str) -> dict:
    """The parameters a launch file sets for the given args (roslaunch --dump-params, nothing started)."""
    run = subprocess.run(["roslaunch", "--dump-params", package, launch, *args], capture_output=True, text=True,
                         timeout=60)
    dumped = yaml.safe_load(run.stdout) if run.returncode == 0 else None
    assert dumped, f"roslaunch could not load {launch} {args}: {run.stderr}{run.stdout}"   # it exits 0 on errors
    return dumped


def set_values(name: str) -> dict:
    """{'/ground_segmentation/key': value, '/local_corrector/key': value} of one parameter set."""
    return {f"/{node}/{k}": v for node in param_sets.NODES
            for k, v in yaml.safe_load(param_sets.set_file(node, name).read_text()).items()}


@pytest.mark.parametrize("args,expect", [([], "robot"), (["param_set:=paper"], "paper"),
                                         (["param_set:=robot", "planner:=straight"], "robot")])
def test_robot_stack_never_loads_the_sim_tuned_set(args, expect):
    dumped = dumped_params("nanuk_bringup", "robot_stack.launch", *args)
    for key, value in set_values(expect).items():
        assert dumped[key] == value, key
    sim = set_values("sim_tuned")
    assert any(dumped[k] != v for k, v in sim.items()), "robot_stack got the sim_tuned values"


def test_robot_stack_refuses_the_sim_tuned_set():
    run = subprocess.run(["roslaunch", "--files", "nanuk_bringup", "robot_stack.launch", "param_set:=sim_tuned"],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode != 0 and "sim_tuned_is_tuned_on_the_simulator" in (run.stderr + run.stdout)


def test_sim_stack_loads_the_sim_tuned_set_over_the_common_files():
    dumped = dumped_params("nanuk_evaluation", "sim_stack.launch", "method:=paper")
    for key, value in set_values("sim_tuned").items():
        assert dumped[key] == value, key
    common = yaml.safe_load((param_sets.CONFIG_DIR / "local_corrector.yaml").read_text())
    assert dumped["/local_corrector/corridor_half_width"] == common["corridor_half_width"]
