"""One source of truth per GroundSegmenterParams field: the struct in ground_segmenter.h (default and unit)
is the definition; validate(), the binding's table, the nodelet (applyConfig and its start-up reads),
cfg/GroundSegmentation.cfg, the YAML under config/ and README_core.md's table must agree with it. Each
test reads those files as text and fails naming the field and both values on any disagreement."""
from __future__ import annotations

import re
from pathlib import Path
from typing import Dict, List, Tuple

import pytest
import yaml

from lidar_local_corrector import param_sets

PKG = Path(__file__).resolve().parents[1]
HEADER = PKG / "include" / "lidar_local_corrector" / "ground_segmenter.h"
ROS_HEADER = PKG / "include" / "lidar_local_corrector" / "ros" / "ground_segmentation_ros.h"
CORE = PKG / "src" / "core" / "ground_segmenter.cpp"
BINDING = PKG / "src" / "python" / "core_py.cpp"
NODELET = PKG / "src" / "ros" / "ground_segmentation_ros.cpp"
CFG = PKG / "cfg" / "GroundSegmentation.cfg"
README = PKG / "README_core.md"

# Fields the nodelet does not read: it takes the sensor origin from TF, so it never estimates one.
NOT_NODELET_PARAMETERS = {"auto_origin", "auto_origin_min_fraction"}
# Fields validate() has nothing to check for (any value is in range).
ANY_VALUE = {"mode", "auto_ground_z", "auto_origin"}
# Common-YAML values that differ from the struct's on purpose (the struct's are KITTI's car), with why.
YAML_NOT_THE_STRUCT_DEFAULT = {
    "min_range": "the UGV's body is about 1 m long; KITTI's car needs 2.7 m",
    "zone_edges": "the first zone starts at min_range",
    "zone_rings": "one more ring in the first zone, which starts 1.7 m nearer",
}
# Pairs validate() checks together (min_range < max_range): a cfg bound of one is tried with the other
# at a value that leaves the pair valid.
PARTNER = {"min_range": ("max_range", 1000.0), "max_range": ("min_range", 0.0)}


def parse_value(text: str):
    """A C++ initialiser as Python: 250 -> 250, 0.8f -> 0.8, true -> True, {2, 4} -> [2, 4], enum -> name."""
    text = text.strip()
    if text.startswith('"'):
        return text.strip('"')
    if text.startswith("{"):
        return [parse_value(v) for v in text.strip("{}").split(",") if v.strip()]
    if text in ("true", "false"):
        return text == "true"
    if "::" in text:
        return text.split("::")[-1].lower()
    return float(text.rstrip("f")) if re.search(r"[.eEf]", text) else int(text)


def struct_fields(header: Path, struct: str) -> Dict[str, Tuple[str, object, str]]:
    """name -> (C++ type, default, unit) of every field of `struct`, read from its header."""
    text = header.read_text()
    body = re.search(r"struct %s\s*\{(.*?)\n\};" % struct, text, re.S).group(1)
    fields = {}
    for m in re.finditer(r"^  ([\w:<>]+) (\w+) = ([^;]+);\s*(?://\s*(?:\[([^\]]+)\])?)?", body, re.M):
        fields[m.group(2)] = (m.group(1), parse_value(m.group(3)), m.group(4) or "")
    return fields


FIELDS = struct_fields(HEADER, "GroundSegmenterParams")


def function_body(path: Path, signature: str) -> str:
    """The text of the function whose definition starts with `signature`, up to its closing brace."""
    text = path.read_text()
    start = text.index(signature)
    end = text.index("\n}\n", start)
    return text[start:end]


def cfg_entries() -> Dict[str, Tuple[str, object, object, object]]:
    """name -> (type, default, min, max) of every parameter of the .cfg (min/max None for bool and str)."""
    entries = {}
    pattern = r'\.add\("(\w+)",\s*(\w+)_t,\s*0,\s*"[^"]*",\s*([^,)]+)(?:,\s*([^,)]+),\s*([^,)]+))?'
    for m in re.finditer(pattern, CFG.read_text()):
        kind, default = m.group(2), m.group(3).strip()
        value = {"double": float, "int": int}.get(kind, lambda v: v)(default)
        if kind == "bool":
            value = default == "True"
        if kind == "str":
            value = default.strip('"')
        bounds = (float(m.group(4)), float(m.group(5))) if m.group(4) else (None, None)
        entries[m.group(1)] = (kind, value, *bounds)
    return entries


def startup_reads() -> List[str]:
    """The fields the nodelet reads once from the parameter server (not reconfigurable)."""
    body = function_body(NODELET, "GroundSegmentationRos::GroundSegmentationRos(")
    return [name for name in re.findall(r'"(\w+)"', body) if name in FIELDS]


def test_every_field_has_a_unit_and_a_default():
    assert len(FIELDS) >= 30, "the struct was not parsed"
    for name, (_, _, unit) in FIELDS.items():
        assert unit, f"GroundSegmenterParams.{name}: its comment starts without a [unit]"


def test_validate_checks_every_field_that_has_a_range():
    body = function_body(CORE, "std::string validate(const GroundSegmenterParams& p)")
    checked = set(re.findall(r"p\.(\w+)", body)) | set(re.findall(r'positive\("(\w+)"', body))
    for name in FIELDS:
        if name not in ANY_VALUE:
            assert name in checked, f"validate() does not check GroundSegmenterParams.{name}"
    assert not checked - set(FIELDS), f"validate() checks fields the struct lacks: {checked - set(FIELDS)}"


def test_the_binding_table_is_the_struct():
    body = function_body(BINDING, "const FieldTable<GroundSegmenterParams>& segmenterFields()")
    table = re.findall(r"FIELD\((\w+)\)", body)
    assert len(table) == len(set(table)), "a field is twice in the binding's table"
    assert set(table) == set(FIELDS) - {"mode"}, (
        f"binding lacks {set(FIELDS) - {'mode'} - set(table)}, has extra {set(table) - set(FIELDS)}")


def test_the_binding_defaults_are_the_struct_defaults():
    """A segmenter built by the binding with every default restated behaves as one built with none."""
    core = pytest.importorskip("lidar_local_corrector.core")
    np = pytest.importorskip("numpy")
    rng = np.random.default_rng(0)
    r, t = rng.uniform(3, 30, 30000), rng.uniform(0, 2 * np.pi, 30000)
    pts = np.c_[r * np.cos(t), r * np.sin(t), rng.normal(0, 0.05, 30000) + (r > 20) * 0.3].astype(np.float32)
    for mode in ("paper", "robust"):
        restated = {k: v for k, (_, v, _) in FIELDS.items() if k != "mode"}
        np.testing.assert_array_equal(core.GroundSegmenter(mode, **restated).segment(pts)[0],
                                      core.GroundSegmenter(mode).segment(pts)[0])


def test_apply_config_copies_each_cfg_parameter_into_its_own_field():
    body = function_body(NODELET, "void applyConfig(const GroundSegmentationConfig& c, GroundSegmenterParams& p)")
    copies = re.findall(r"p\.(\w+) = (?:static_cast<\w+>\()?c\.(\w+)\)?;", body)
    assert copies, "applyConfig was not parsed"
    for field, config in copies:
        assert field == config, f"applyConfig: p.{field} = c.{config}"
    copied = {f for f, _ in copies} | ({"mode"} if "parseSegmentationMode(c.mode)" in body else set())
    assert copied == set(cfg_entries()), (
        f"cfg parameters not copied: {set(cfg_entries()) - copied}; copied but not in the cfg: "
        f"{copied - set(cfg_entries())}")


def test_every_field_reaches_the_nodelet_once():
    reconfigurable, startup = set(cfg_entries()), startup_reads()
    assert len(startup) == len(set(startup)), f"a start-up parameter is read twice: {startup}"
    assert not reconfigurable & set(startup), f"both reconfigurable and start-up: {reconfigurable & set(startup)}"
    reached = reconfigurable | set(startup) | NOT_NODELET_PARAMETERS
    assert reached == set(FIELDS), f"the nodelet never reads {set(FIELDS) - reached}"


def test_cfg_defaults_are_the_struct_defaults_and_its_bounds_pass_validation():
    core = pytest.importorskip("lidar_local_corrector.core")
    for name, (kind, default, lo, hi) in cfg_entries().items():
        assert name in FIELDS, f"cfg/GroundSegmentation.cfg: {name} is no GroundSegmenterParams field"
        expected = FIELDS[name][1]
        if kind == "double":
            assert default == pytest.approx(expected), f"{name}: cfg default {default}, struct {expected}"
        else:
            assert default == expected, f"{name}: cfg default {default!r}, struct {expected!r}"
        if lo is None:
            continue
        assert lo <= default <= hi, f"{name}: cfg default {default} outside its bounds [{lo}, {hi}]"
        for bound in (lo, hi):
            value = int(bound) if kind == "int" else bound
            extra = dict([PARTNER[name]]) if name in PARTNER else {}
            try:
                core.GroundSegmenter("robust", **{name: value}, **extra)
            except ValueError as e:
                pytest.fail(f"cfg/GroundSegmentation.cfg lets {name} be {value}, which validate() refuses: {e}")


def yaml_values(path: Path) -> Dict:
    return yaml.safe_load(path.read_text()) or {}


def yaml_files() -> List[Path]:
    return [param_sets.CONFIG_DIR / "ground_segmentation.yaml"] + [
        param_sets.set_file("ground_segmentation", s) for s in param_sets.SETS]


@pytest.mark.parametrize("path", yaml_files(), ids=lambda p: str(p.relative_to(param_sets.CONFIG_DIR)))
def test_every_yaml_key_is_a_parameter_the_nodelet_reads_with_a_unit(path):
    wrapper = struct_fields(ROS_HEADER, "GroundSegmentationRosParams")
    readable = set(cfg_entries()) | set(startup_reads()) | set(wrapper)
    lines = {m.group(1): m.group(2) for m in re.finditer(r"^(\w+):[^#\n]*(#.*)?$", path.read_text(), re.M)}
    for key in yaml_values(path):
        assert key in readable, f"{path.name}: {key} is nothing the GroundSegmentation nodelet reads"
        assert re.search(r"\(([^)]+)\)", lines.get(key) or ""), f"{path.name}: {key} has no (unit) in its comment"


def test_common_yaml_restates_the_defaults_except_where_it_says_why():
    common = yaml_values(param_sets.CONFIG_DIR / "ground_segmentation.yaml")
    wrapper = struct_fields(ROS_HEADER, "GroundSegmentationRosParams")
    for key, value in common.items():
        expected = FIELDS[key][1] if key in FIELDS else wrapper[key][1]
        if key in FIELDS and key in YAML_NOT_THE_STRUCT_DEFAULT:
            assert value != pytest.approx(expected), f"{key}: now the struct default; drop it from the exceptions"
            continue
        if isinstance(value, str):
            assert value == expected, f"{key}: YAML {value!r}, struct {expected!r}"
        else:
            assert value == pytest.approx(expected), f"{key}: YAML {value}, struct default {expected}"


def readme_rows() -> Dict[str, Tuple[str, str]]:
    """name -> (default, unit) of README_core.md's GroundSegmenterParams table (one field per row)."""
    text = README.read_text()
    table = text[text.index("### Parameters (`GroundSegmenterParams`)"):]
    table = table[:table.index("\n\n", table.index("| field"))]
    rows = {}
    for m in re.finditer(r"^\| `(\w+)` \| ([^|]+) \| ([^|]+) \|", table, re.M):
        rows[m.group(1)] = (m.group(2).strip(), m.group(3).strip())
    return rows


def test_readme_table_lists_every_field_with_the_struct_default_and_unit():
    rows = readme_rows()
    assert set(rows) == set(FIELDS), f"README lacks {set(FIELDS) - set(rows)}, has extra {set(rows) - set(FIELDS)}"
    for name, (default, unit) in rows.items():
        _, expected, struct_unit = FIELDS[name]
        if isinstance(expected, list):
            got = [parse_value(v) for v in default.split()]
            assert got == pytest.approx(expected), f"README {name}: {default}, struct {expected}"
        elif isinstance(expected, bool) or isinstance(expected, str):
            assert default.lower() == str(expected).lower(), f"README {name}: {default}, struct {expected}"
        else:
            assert float(default) == pytest.approx(expected), f"README {name}: {default}, struct {expected}"
        assert unit == struct_unit, f"README {name}: unit {unit!r}, struct [{struct_unit}]"


def test_offline_tools_drop_exactly_the_wrappers_parameters():
    # nodelet_params.segmenter_params() hands the YAML to the binding minus these: a wrapper parameter missing
    # from the list breaks every benchmark that builds the nodelet's segmenter
    from lidar_local_corrector.nodelet_params import WRAPPER_KEYS
    assert WRAPPER_KEYS == set(struct_fields(ROS_HEADER, "GroundSegmentationRosParams")) | {"mode"}
