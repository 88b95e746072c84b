"""segment_cloud end to end: every scan and format in ../shared/data/lidar, a rosbag, bad input."""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from lidar_local_corrector import cloud_io

PKG = Path(__file__).resolve().parents[1]
ROOT = PKG.parents[1]
DATA = ROOT.parent / "shared" / "data" / "lidar"
SCRIPT = PKG / "scripts" / "segment_cloud"
GROUND = (9, 10, 11, 12, 17)


def real_inputs():
    if not DATA.is_dir():
        return []
    files = sorted(DATA.glob("semantickitti/*points_*.npy")) + sorted(DATA.glob("semantickitti/*.bin"))
    return files + sorted(DATA.glob("pcd/*.pcd"))


def run(args):
    return subprocess.run(["/usr/bin/python3", str(SCRIPT)] + [str(a) for a in args],
                          capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("mode", ["paper", "robust"])
@pytest.mark.parametrize("path", real_inputs() or [None], ids=lambda p: p.name if p else "absent")
def test_every_real_scan(tmp_path, path, mode):
    if path is None:
        pytest.skip(f"{DATA} absent (../shared/data not mounted)")
    out = tmp_path / "labels.npy"
    res = run(["--input", path, "--mode", mode, "--out", out])
    assert res.returncode == 0, res.stderr
    labels = np.load(out)
    n = len(cloud_io.read_cloud(str(path)))
    assert labels.shape == (n,) and labels.dtype == np.uint8 and set(np.unique(labels)) <= {0, 1}
    assert f"points: {n}" in res.stdout and "ground:" in res.stdout and "time:" in res.stdout
    if mode == "robust":  # a real outdoor scan has ground and obstacles (paper mode fails on whole scans)
        assert 0.05 < labels.mean() < 0.95, res.stdout
    label_file = path.with_name(path.name.replace("points", "labels"))
    if mode == "robust" and label_file.exists() and label_file != path:
        truth = np.load(label_file).ravel()
        valid, ground, mask = truth != 0, np.isin(truth, GROUND), labels.astype(bool)
        tp = np.sum(mask & ground & valid)
        f1 = 2 * tp / (2 * tp + np.sum(mask & ~ground & valid) + np.sum(~mask & ground & valid))
        assert f1 > 0.9, f"{path.name}: ground F1 {f1:.3f}"


def test_bag_input_matches_npy_input(tmp_path):
    sys.path.insert(0, str(Path(__file__).parent))
    from test_lidar_cloud_io import write_bag
    src = DATA / "semantickitti" / "kitti_01_points_000000.npy"
    if not src.exists():
        pytest.skip(f"{src} absent (../shared/data not mounted)")
    pts = np.load(src)
    write_bag(tmp_path / "scan.bag", [pts[:1000], pts])
    assert run(["--input", src, "--out", tmp_path / "a.npy"]).returncode == 0
    res = run(["--input", f"{tmp_path / 'scan.bag'}:/velodyne_points#1", "--out", tmp_path / "b.npy"])
    assert res.returncode == 0, res.stderr
    np.testing.assert_array_equal(np.load(tmp_path / "a.npy"), np.load(tmp_path / "b.npy"))


def test_synthetic_pcd_and_params(tmp_path):
    rng = np.random.default_rng(0)
    r, t = rng.uniform(3, 20, 20000), rng.uniform(0, 2 * np.pi, 20000)
    x, y = r * np.cos(t), r * np.sin(t)
    z = np.where((x > 6) & (x < 8) & (np.abs(y) < 1), 1.0, 0.0) - 1.7  # a 1 m block on flat ground
    path = tmp_path / "s.pcd"
    cloud_io.write_pcd(str(path), {"x": x.astype(np.float32), "y": y.astype(np.float32),
                                   "z": z.astype(np.float32)}, data="binary_compressed")
    res = run(["--input", path, "--mode", "paper", "--out", tmp_path / "l.npy", "--param", "num_lpr=100"])
    assert res.returncode == 0, res.stderr
    np.testing.assert_array_equal(np.load(tmp_path / "l.npy"), (z < -1.0).astype(np.uint8))


def test_sensor_origin_reaches_the_core(tmp_path):
    """--sensor-origin X Y: the labels of a cloud taken at (30, 5) are those of the binding told so."""
    from lidar_local_corrector import core
    rng = np.random.default_rng(1)
    r, t = rng.uniform(3, 30, 30000), rng.uniform(0, 2 * np.pi, 30000)
    x, y = 30 + r * np.cos(t), 5 + r * np.sin(t)
    z = np.where((np.abs(x - 37) < 1) & (np.abs(y - 5) < 1), 1.0, 0.0) + rng.normal(0, 0.01, 30000)
    pts = np.c_[x, y, z].astype(np.float32)
    np.save(tmp_path / "c.npy", pts)
    res = run(["--input", tmp_path / "c.npy", "--mode", "robust", "--sensor-origin", "30", "5",
               "--param", "auto_origin=false", "--out", tmp_path / "l.npy"])
    assert res.returncode == 0, res.stderr
    expected = core.GroundSegmenter("robust", auto_origin=False).segment(pts, sensor_origin=(30.0, 5.0))[0]
    np.testing.assert_array_equal(np.load(tmp_path / "l.npy"), expected.astype(np.uint8))
    at_zero = core.GroundSegmenter("robust", auto_origin=False).segment(pts)[0]
    assert not np.array_equal(at_zero, expected)


def bad_inputs(tmp_path):
    """(name, arguments, fragment of the message) of every bad input the issue lists, and more."""
    (tmp_path / "bad.bin").write_bytes(b"123")
    np.save(tmp_path / "two.npy", np.zeros((300, 2), np.float32))
    np.save(tmp_path / "ok.npy", np.zeros((300, 3), np.float32))
    (tmp_path / "noz.pcd").write_text("VERSION 0.7\nFIELDS x y\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\nWIDTH 1\n"
                                      "HEIGHT 1\nPOINTS 1\nDATA ascii\n1 2\n")
    out = tmp_path / "l.npy"
    return [
        ("missing-file", ["--input", tmp_path / "absent.bin", "--out", out], "no such file"),
        ("bin-size", ["--input", tmp_path / "bad.bin", "--out", out], "multiple of 16"),
        ("pcd-without-z", ["--input", tmp_path / "noz.pcd", "--out", out], "no z field"),
        ("npy-two-columns", ["--input", tmp_path / "two.npy", "--out", out], "[n, 3]"),
        ("unknown-param", ["--input", tmp_path / "ok.npy", "--out", out, "--param", "bogus=1"],
         "unknown parameter 'bogus'"),
        ("out-dir-missing", ["--input", tmp_path / "ok.npy", "--out", tmp_path / "no" / "l.npy"], "does not exist"),
        ("no-arguments", [], "required"),
    ]


@pytest.mark.parametrize("case", range(7), ids=["missing-file", "bin-size", "pcd-without-z", "npy-two-columns",
                                                "unknown-param", "out-dir-missing", "no-arguments"])
def test_bad_input_exits_2_with_a_message(tmp_path, case):
    name, args, fragment = bad_inputs(tmp_path)[case]
    res = run(args)
    assert res.returncode == 2, (name, res.returncode, res.stderr)
    assert fragment in res.stderr, res.stderr
    assert not (tmp_path / "l.npy").exists()
