"""robot_stack.launch brings the stack up without the simulator: no launch file it reads and no node it
starts belongs to nanuk_sim or nanuk_evaluation, for every method and planner; it refuses the
simulator-tuned parameter set and unknown methods (roslaunch's own parser, nothing started)."""
from __future__ import annotations

import subprocess

import pytest
import rospkg

SIMULATION_PACKAGES = ("nanuk_sim", "nanuk_evaluation")
ARGS = [["method:=paper"], ["method:=baseline"], ["method:=fused", "planner:=dem", "bundle:=/tmp/bundle"],
        ["method:=paper", "static_map_odom:=true", "rviz:=true"]]


def roslaunch(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["roslaunch", *args], capture_output=True, text=True, timeout=60)


def launch_nodes(launch: str, args: list[str]) -> list:
    """The nodes roslaunch would start (package, type, name), from roslaunch's own config loader."""
    import roslaunch.config
    import roslaunch.xmlloader
    path = rospkg.RosPack().get_path("nanuk_bringup") + "/launch/" + launch
    config = roslaunch.config.ROSLaunchConfig()
    roslaunch.xmlloader.XmlLoader().load(path, config, argv=["roslaunch", path, *args], verbose=False)
    return config.nodes


@pytest.mark.parametrize("args", ARGS)
def test_robot_stack_reads_no_simulator_file(args):
    run = roslaunch("--files", "nanuk_bringup", "robot_stack.launch", *args)
    assert run.returncode == 0, run.stderr
    files = run.stdout.split()
    assert files and not [f for f in files if any(f"/{p}/" in f for p in SIMULATION_PACKAGES)], files


@pytest.mark.parametrize("args", ARGS)
def test_robot_stack_starts_no_simulator_node(args):
    nodes = launch_nodes("robot_stack.launch", args)
    assert {n.package for n in nodes}.isdisjoint(SIMULATION_PACKAGES)
    assert "path_adjuster" in {n.package for n in nodes}


def test_methods_start_their_nodes():
    def names(method: str) -> set[str]:
        return {n.name for n in launch_nodes("robot_stack.launch", [f"method:={method}"])}
    assert {"local_corrector", "ground_segmentation", "path_adjuster"} <= names("paper")
    assert "local_planner" in names("fused") and "local_corrector" not in names("fused")
    assert names("baseline") == {"straight_path_publisher", "path_adjuster"}


def test_robot_stack_refuses_sim_tuned_and_unknown_methods():
    run = roslaunch("--files", "nanuk_bringup", "robot_stack.launch", "param_set:=sim_tuned")
    assert run.returncode != 0 and "sim_tuned_is_tuned_on_the_simulator" in run.stderr + run.stdout
    run = roslaunch("--files", "nanuk_bringup", "robot_stack.launch", "method:=teleport")
    assert run.returncode != 0 and "method_must_be_paper_baseline_or_fused" in run.stderr + run.stdout
