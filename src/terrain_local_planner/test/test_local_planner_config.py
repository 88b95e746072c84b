"""config/local_planner.yaml against the cores: every core key is a field the binding accepts, and its value
is the struct's default (one value per parameter: the header's; the YAML restates it with its unit)."""
from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

PKG = Path(__file__).resolve().parents[1]
HEADERS = {"TerrainMap": "terrain_map.h", "Traversability": "traversability.h", "LocalPlanner": "local_planner.h",
           "ScanRegistration": "scan_registration.h"}
STRUCTS = {"TerrainMap": "TerrainMapParams", "Traversability": "TraversabilityParams",
           "LocalPlanner": "LocalPlannerParams", "RouteRecovery": "RouteRecoveryParams",
           "ScanRegistration": "ScanRegistrationParams"}
PREFIX = {"ScanRegistration": "registration_"}   # its parameters are its fields with this prefix
WRAPPER_ONLY = {"RouteRecovery": "route_recovery.h"}   # cores only the ROS wrapper uses (no binding)


def struct_defaults(core: str) -> dict[str, float]:
    """name -> default of the scalar fields of a params struct, read from its header."""
    text = (PKG / "include" / "terrain_local_planner" / {**HEADERS, **WRAPPER_ONLY}[core]).read_text()
    body = re.search(r"struct %s\s*\{(.*?)\n\};" % STRUCTS[core], text, re.S).group(1)
    return {m.group(2): float(m.group(3)) for m in
            re.finditer(r"^\s*(double|int|float)\s+(\w+)\s*=\s*([-+0-9.eE]+)\s*;", body, re.M)}


def test_yaml_values_are_the_struct_defaults_and_every_field_is_in_the_yaml():
    cfg = yaml.safe_load((PKG / "config" / "local_planner.yaml").read_text())
    for core in {**HEADERS, **WRAPPER_ONLY}:
        defaults = struct_defaults(core)
        assert defaults, core
        for field, value in defaults.items():
            name = PREFIX.get(core, "") + field
            assert name in cfg, f"{STRUCTS[core]}.{field} is missing from config/local_planner.yaml (as {name})"
            assert cfg[name] == pytest.approx(value), f"{name}: YAML {cfg[name]} vs {STRUCTS[core]} default {value}"


def test_the_binding_accepts_every_core_key_of_the_yaml():
    core = pytest.importorskip("terrain_local_planner.core")
    cfg = yaml.safe_load((PKG / "config" / "local_planner.yaml").read_text())
    for name in HEADERS:
        keys = {k: cfg[PREFIX.get(name, "") + k] for k in struct_defaults(name)}
        getattr(core, name)(**keys)   # TypeError on a name the struct does not have


def test_the_reconfigure_defaults_are_the_struct_defaults():
    cfg = (PKG / "cfg" / "LocalPlanner.cfg").read_text()
    found = {m.group(1): float(m.group(2)) for m in
             re.finditer(r'\.add\("(\w+)",\s*double_t,\s*0,\s*"[^"]*",\s*([-+0-9.eE]+)', cfg)}
    assert len(found) >= 9
    defaults = {}
    for core in HEADERS:
        defaults.update(struct_defaults(core))
    for name, value in found.items():
        assert name in defaults, f"cfg/LocalPlanner.cfg: {name} is no field of the cores' params"
        assert value == pytest.approx(defaults[name]), f"{name}: cfg {value} vs struct {defaults[name]}"
