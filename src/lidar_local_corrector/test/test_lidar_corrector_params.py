"""One value per LocalCorrector parameter. A parameter is written in the params struct (its default, with
the unit and meaning in a comment), the nodelet's applyConfig (reconfigurable ones) or pnh_.param calls
(start-up ones), cfg/LocalCorrector.cfg, config/local_corrector.yaml with config/sets/<set>/, the binding's
keyword table and the README_core.md table. The struct default is the paper's value; these tests fail on
any disagreement between the places: a default that differs, a name that is missing or maps to another
field, a set value the core rejects or the README misstates."""
from __future__ import annotations

import re
from pathlib import Path
from typing import Dict, Tuple, Union

import pytest
import yaml

from lidar_local_corrector import param_sets

PKG = Path(__file__).resolve().parents[1]
INCLUDE = PKG / "include" / "lidar_local_corrector"
Value = Union[bool, int, float, str]

# The core structs and their headers, keyed by the part of LocalCorrectorParams that holds them.
STRUCTS = {"slope": ("slope_monitor.h", "SlopeMonitorParams"),
           "steering": ("obstacle_steering.h", "ObstacleSteeringParams"),
           "memory": ("obstacle_memory.h", "ObstacleMemoryParams")}
# ROS names that are not the field name: the memory's carry their unit.
RENAMED = {"memory_duration_s": ("memory", "duration"), "memory_radius_m": ("memory", "radius"),
           "memory_resolution_m": ("memory", "resolution")}
NOT_PARAMETERS = {("memory", "min_height")}  # LocalCorrector sets it to min_obstacle_height
WRAPPER = ("ros/local_corrector_ros.h", "LocalCorrectorRosParams")


def parse_value(text: str) -> Value:
    text = text.strip()
    if text in ("true", "false"):
        return text == "true"
    if text.startswith('"'):
        return text.strip('"')
    return float(text.rstrip("f")) if re.search(r"[.eE]", text) else int(text)


def struct_fields(header: str, struct: str) -> Dict[str, Value]:
    """name -> default of the scalar fields of a params struct, read from its header."""
    text = (INCLUDE / header).read_text()
    body = re.search(r"struct %s\s*\{(.*?)\n\};" % struct, text, re.S).group(1)
    return {m.group(2): parse_value(m.group(3)) for m in
            re.finditer(r"^\s*(double|int|bool|float|std::string)\s+(\w+)\s*=\s*([^;]+);", body, re.M)}


def core_parameters() -> Dict[str, Tuple[str, str, Value]]:
    """ROS name -> (part, field, struct default) of every LocalCorrectorParams parameter."""
    out = {}
    renamed = {v: k for k, v in RENAMED.items()}
    for part, (header, struct) in STRUCTS.items():
        for field, default in struct_fields(header, struct).items():
            if (part, field) not in NOT_PARAMETERS:
                out[renamed.get((part, field), field)] = (part, field, default)
    return out


def cfg_entries() -> Dict[str, Tuple[str, Value, Tuple]]:
    """name -> (type, default, (min, max) or ()) of cfg/LocalCorrector.cfg."""
    text = (PKG / "cfg" / "LocalCorrector.cfg").read_text()
    out = {}
    for m in re.finditer(r'\.add\("(\w+)",\s*(\w+)_t,\s*0,\s*"[^"]*",\s*([^,)]+)(?:,\s*([^,)]+),\s*([^,)]+))?\)',
                         text):
        default = {"True": True, "False": False}.get(m.group(3).strip(), None)
        default = parse_value(m.group(3)) if default is None else default
        bounds = (float(m.group(4)), float(m.group(5))) if m.group(4) else ()
        out[m.group(1)] = (m.group(2), default, bounds)
    return out


def common_yaml() -> dict:
    return yaml.safe_load((param_sets.CONFIG_DIR / "local_corrector.yaml").read_text())


def same(a: Value, b: Value) -> bool:
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b or (isinstance(a, bool) and isinstance(b, bool) and a == b)
    if isinstance(a, str) or isinstance(b, str):
        return a == b
    return a == pytest.approx(b, rel=1e-12, abs=1e-12)


def test_the_structs_are_read():
    params = core_parameters()
    assert len(params) == 30, sorted(params)
    assert params["memory_duration_s"] == ("memory", "duration", 0.0)
    assert params["clearance_width"] == ("steering", "clearance_width", False)
    assert params["window_size"] == ("slope", "window_size", 40)


def test_cfg_defaults_are_the_struct_defaults_and_inside_their_range():
    cfg = cfg_entries()
    params = core_parameters()
    wrapper = struct_fields(*WRAPPER)
    for name, (kind, default, bounds) in cfg.items():
        assert name in params or name in wrapper, f"cfg/LocalCorrector.cfg: {name} is no parameter of the structs"
        expected = params[name][2] if name in params else wrapper[name]
        assert same(default, expected), f"{name}: cfg default {default} vs struct default {expected}"
        if bounds:
            assert bounds[0] <= default <= bounds[1], f"{name}: default {default} outside the cfg range {bounds}"


def test_every_parameter_is_reconfigurable_or_read_at_start_up():
    cfg = cfg_entries()
    source = (PKG / "src" / "ros" / "local_corrector_ros.cpp").read_text()
    startup = set(re.findall(r'pnh_\.param\("(\w+)"', source))
    for name in core_parameters():
        assert (name in cfg) != (name in startup), f"{name}: in the cfg xor read with pnh_.param at start-up"
    for name in struct_fields(*WRAPPER):
        assert name in cfg or name in startup, f"LocalCorrectorRosParams.{name} is never read"


def test_apply_config_sets_the_field_of_the_same_name():
    source = (PKG / "src" / "ros" / "local_corrector_ros.cpp").read_text()
    body = re.search(r"void applyConfig\([^)]*\)\s*\{(.*?)\n\}", source, re.S).group(1)
    assigned = {m.group(3): (m.group(1), m.group(2)) for m in
                re.finditer(r"^\s*(p\.\w+|r)\.(\w+) = c\.(\w+);", body, re.M)}
    params = core_parameters()
    wrapper = struct_fields(*WRAPPER)
    assert set(assigned) == set(cfg_entries()), "applyConfig must set exactly the cfg's parameters"
    for name, (target, field) in assigned.items():
        if name in params:
            part, expected_field, _ = params[name]
            assert (target, field) == (f"p.{part}", expected_field), f"applyConfig: c.{name} -> {target}.{field}"
        else:
            assert target == "r" and field == name and name in wrapper, f"applyConfig: c.{name} -> {target}.{field}"


def test_the_paper_set_is_the_struct_defaults_and_the_common_file_restates_them():
    values = param_sets.load("local_corrector", "paper")
    common = common_yaml()
    for name, (_, _, default) in core_parameters().items():
        assert name in values, f"{name} is in neither config/local_corrector.yaml nor sets/paper/"
        assert same(values[name], default), f"{name}: paper set {values[name]} vs struct default {default}"
    for name, default in struct_fields(*WRAPPER).items():
        assert name in common, f"LocalCorrectorRosParams.{name} is missing from config/local_corrector.yaml"
        assert same(common[name], default), f"{name}: YAML {common[name]} vs LocalCorrectorRosParams {default}"


def core_values(param_set: str) -> dict:
    params = core_parameters()
    return {k: v for k, v in param_sets.load("local_corrector", param_set).items() if k in params}


@pytest.mark.parametrize("param_set", param_sets.SETS)
def test_every_set_gives_every_parameter_inside_the_cfg_range(param_set):
    values = param_sets.load("local_corrector", param_set)
    cfg = cfg_entries()
    for name in core_parameters():
        assert name in values, f"{param_set}: {name} missing"
        if name in cfg and cfg[name][2]:
            low, high = cfg[name][2]
            assert low <= values[name] <= high, f"{param_set}: {name} {values[name]} outside the cfg range"


def test_the_binding_defaults_are_the_struct_defaults():
    core = pytest.importorskip("lidar_local_corrector.core")
    bound = core.LocalCorrector().params()
    params = core_parameters()
    assert set(bound) == set(params), "the binding's keyword table and the structs name other parameters"
    for name, (_, _, default) in params.items():
        assert same(bound[name], default), f"{name}: binding {bound[name]} vs struct {default}"


@pytest.mark.parametrize("param_set", param_sets.SETS)
def test_the_core_accepts_every_set_and_holds_its_values(param_set):
    core = pytest.importorskip("lidar_local_corrector.core")
    values = core_values(param_set)
    bound = core.LocalCorrector(**values).params()   # ValueError when the core's validate() refuses one
    for name, value in values.items():
        assert same(bound[name], value), f"{param_set}: {name} set {value}, held {bound[name]}"


def readme_table() -> Dict[str, Tuple[str, ...]]:
    """README_core.md's parameter table: name -> (paper, robot, sim_tuned) cells."""
    text = (PKG / "README_core.md").read_text()
    table = re.search(r"<!-- corrector parameters -->\n(.*?)\n<!-- end -->", text, re.S).group(1)
    rows = {}
    for line in table.splitlines()[2:]:
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        rows[cells[0].strip("`")] = tuple(cells[1:4])
    return rows


def readme_value(cell: str) -> Value:
    return parse_value(cell.replace("`", "").split(" ")[0])


def test_the_readme_table_states_each_set_value():
    rows = readme_table()
    assert set(rows) == set(core_parameters()), "README_core.md's table and the structs name other parameters"
    for i, param_set in enumerate(("paper", "robot", "sim_tuned")):
        values = param_sets.load("local_corrector", param_set)
        for name, cells in rows.items():
            assert same(readme_value(cells[i]), values[name]), f"README {param_set} {name}: {cells[i]} vs {values[name]}"
