"""sim_stack.launch is the simulator under nanuk_bringup's stack.launch: for every method it starts the
nodes robot_stack.launch starts on a robot, plus the simulator (and the DEM planner's goal relay), and
given the same parameter set, cruise speed and LiDAR frame the stack's nodes get the same parameters
(roslaunch's own config loader, nothing started)."""
from __future__ import annotations

import pytest
import rospkg

SIMULATION_ONLY = {"sim", "goal_relay"}
ROBOT_ONLY = {"map_odom_identity"}


def load(package: str, launch: str, args: list[str]):
    import roslaunch.config
    import roslaunch.xmlloader
    path = rospkg.RosPack().get_path(package) + "/launch/" + launch
    config = roslaunch.config.ROSLaunchConfig()
    roslaunch.xmlloader.XmlLoader().load(path, config, argv=["roslaunch", path, *args], verbose=False)
    return config


@pytest.mark.parametrize("method,planner", [("paper", "straight"), ("baseline", "straight"), ("fused", "straight"),
                                            ("fused", "dem"), ("paper", "dem"), ("fused", "map")])
def test_same_nodes_as_on_the_robot_plus_the_simulator(method, planner):
    extra = [f"planner:={planner}"] + (["bundle:=/tmp/bundle"] if planner == "dem" else [])
    sim = load("nanuk_evaluation", "sim_stack.launch", [f"method:={method}", *extra])
    robot = load("nanuk_bringup", "robot_stack.launch", [f"method:={method}", *extra])
    nodes = {(n.package, n.type, n.name) for n in sim.nodes if n.name not in SIMULATION_ONLY}
    assert nodes == {(n.package, n.type, n.name) for n in robot.nodes if n.name not in ROBOT_ONLY}
    assert "sim" in {n.name for n in sim.nodes}
    assert ("goal_relay" in {n.name for n in sim.nodes}) == (planner in ("dem", "map"))


def test_fused_in_simulation_plans_on_the_blind_prior_and_replans():
    """The default global path of fused (not on a bundle) is the planner on sim/prior_map, and the local planner
    asks it for routes and takes the map's lethal cells as its prior; paper keeps the straight line."""
    sim = load("nanuk_evaluation", "sim_stack.launch", ["method:=fused"])
    assert sim.params["/global_planner/map_topic"].value == "sim/prior_map"
    assert sim.params["/local_planner/replan_service"].value == "replan"
    assert sim.params["/local_planner/prior_map_topic"].value == "sim/prior_map"
    paper = load("nanuk_evaluation", "sim_stack.launch", ["method:=paper"])
    assert "global_planner" not in {n.name for n in paper.nodes}
    straight = load("nanuk_evaluation", "sim_stack.launch", ["method:=fused", "planner:=straight"])
    assert straight.params["/local_planner/replan_service"].value == ""


@pytest.mark.parametrize("method", ["paper", "fused"])
def test_with_the_same_set_speed_and_lidar_frame_the_stack_gets_the_robots_parameters(method):
    # The same global planner on both sides (fused's default in simulation is the planner on sim/prior_map,
    # whose topic the robot's map_server would not share).
    sim = load("nanuk_evaluation", "sim_stack.launch", [f"method:={method}", "param_set:=robot", "linear_speed:=0.5",
                                                         "planner:=straight"])
    robot = load("nanuk_bringup", "robot_stack.launch", [f"method:={method}", "lidar_frame:=lidar",
                                                         "cpu_dma_latency_us:=-1"])   # -1: the config's, as in sim_stack
    stack = ("/ground_segmentation/", "/local_corrector/", "/local_planner/", "/path_adjuster/")
    values = {k: v.value for k, v in sim.params.items() if k.startswith(stack)}
    assert values and values == {k: v.value for k, v in robot.params.items() if k.startswith(stack)}


def test_wait_for_recorder_gates_the_simulators_clock_on_the_recorders_topics():
    gated = load("nanuk_evaluation", "sim_stack.launch", ["wait_for_recorder:=true"])
    assert gated.params["/sim/start_after_subscribers"].value == ["ground_truth/odom", "sim/events"]
    assert "/sim/start_after_subscribers" not in load("nanuk_evaluation", "sim_stack.launch", []).params


def test_the_straight_paths_clock_waits_for_the_path_and_the_planners_does_not():
    def gate(*args: str):
        param = load("nanuk_evaluation", "sim_stack.launch", list(args)).params.get("/sim/start_after_messages")
        return param and param.value
    assert gate() == ["global_path"]
    assert not gate("method:=fused")   # the planner on sim/prior_map plans from the vehicle's TF
