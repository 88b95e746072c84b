"""cloud_io readers: every format written and read back, LZF against Debian's liblzf, real files, bad files."""
import ctypes
import ctypes.util
import struct
from pathlib import Path

import numpy as np
import pytest

from lidar_local_corrector import cloud_io

ROOT = Path(__file__).resolve().parents[3]
DATA = ROOT.parent / "shared" / "data" / "lidar"


def sample_fields(n: int = 500, seed: int = 0):
    rng = np.random.default_rng(seed)
    xyz = rng.uniform(-30, 30, (n, 3)).astype(np.float32)
    xyz[7] = np.nan  # a no-return point stays in place
    return {"x": xyz[:, 0], "y": xyz[:, 1], "z": xyz[:, 2],
            "intensity": rng.integers(0, 255, n).astype(np.uint8),
            "ring": rng.integers(0, 128, n).astype(np.uint16),
            "timestamp": rng.uniform(0, 1e9, n).astype(np.float64)}


def liblzf():
    name = ctypes.util.find_library("lzf")
    if not name:
        pytest.skip("Debian's liblzf1 is not installed (apt-get install liblzf1): no independent LZF oracle")
    lib = ctypes.CDLL(name)
    for fn in (lib.lzf_decompress, lib.lzf_compress):
        fn.restype = ctypes.c_uint
        fn.argtypes = [ctypes.c_void_p, ctypes.c_uint, ctypes.c_void_p, ctypes.c_uint]
    return lib


@pytest.mark.parametrize("data", ["ascii", "binary", "binary_compressed"])
def test_pcd_round_trip_keeps_every_field(tmp_path, data):
    fields = sample_fields()
    path = tmp_path / f"cloud_{data}.pcd"
    cloud_io.write_pcd(str(path), fields, data=data)
    cloud = cloud_io.read_cloud(str(path))
    assert cloud.xyz.shape == (500, 3) and cloud.xyz.dtype == np.float32
    np.testing.assert_array_equal(np.isnan(cloud.xyz).any(axis=1), np.arange(500) == 7)
    for name, values in fields.items():
        np.testing.assert_array_equal(cloud.fields[name], values, err_msg=name)
    assert path.read_bytes().count(b"DATA " + data.encode()) == 1


def test_binary_compressed_pcd_written_here_decompresses_with_liblzf(tmp_path):
    lib = liblzf()
    fields = sample_fields(2000, seed=1)
    path = tmp_path / "c.pcd"
    cloud_io.write_pcd(str(path), fields, data="binary_compressed")
    raw = path.read_bytes()
    pos = raw.index(b"DATA binary_compressed\n") + len(b"DATA binary_compressed\n")
    compressed, size = struct.unpack_from("<II", raw, pos)
    out = ctypes.create_string_buffer(size)
    assert lib.lzf_decompress(raw[pos + 8:pos + 8 + compressed], compressed, out, size) == size
    # PCD's compressed layout is field-major: all x, then all y, ...
    expected = b"".join(np.ascontiguousarray(v).tobytes() for v in fields.values())
    assert out.raw == expected


def test_python_lzf_matches_liblzf_both_ways():
    lib = liblzf()
    rng = np.random.default_rng(2)
    payload = (np.repeat(rng.integers(0, 50, 3000), 4).astype(np.float32).tobytes() + b"abc" * 500)
    ours = cloud_io.lzf_compress_py(payload)
    assert len(ours) < len(payload)
    out = ctypes.create_string_buffer(len(payload))
    assert lib.lzf_decompress(ours, len(ours), out, len(payload)) == len(payload)
    assert out.raw == payload
    cap = len(payload) * 2
    buf = ctypes.create_string_buffer(cap)
    got = lib.lzf_compress(payload, len(payload), buf, cap)
    assert cloud_io.lzf_decompress_py(buf.raw[:got], len(payload)) == payload


def test_lzf_overlapping_back_reference():
    # literal "abc" then a back reference of 6 bytes at distance 3: "abcabcabc"
    stream = bytes([2]) + b"abc" + bytes([(4 << 5) | 0, 2])
    assert cloud_io.lzf_decompress_py(stream, 9) == b"abcabcabc"
    with pytest.raises(cloud_io.CloudFormatError):
        cloud_io.lzf_decompress_py(stream, 12)


def test_kitti_bin_and_npy(tmp_path):
    pts = np.random.default_rng(3).normal(size=(321, 4)).astype(np.float32)
    pts.tofile(tmp_path / "scan.bin")
    cloud = cloud_io.read_cloud(str(tmp_path / "scan.bin"))
    np.testing.assert_array_equal(cloud.xyz, pts[:, :3])
    np.testing.assert_array_equal(cloud.fields["intensity"], pts[:, 3])
    for cols in (3, 4):
        np.save(tmp_path / f"p{cols}.npy", pts[:, :cols].astype(np.float64))
        cloud = cloud_io.read_cloud(str(tmp_path / f"p{cols}.npy"))
        np.testing.assert_allclose(cloud.xyz, pts[:, :3])
        assert cloud.xyz.dtype == np.float32


def test_bad_files_have_clear_errors(tmp_path):
    (tmp_path / "odd.bin").write_bytes(b"x" * 17)
    with pytest.raises(cloud_io.CloudFormatError, match="multiple of 16"):
        cloud_io.read_cloud(str(tmp_path / "odd.bin"))
    np.save(tmp_path / "flat.npy", np.zeros((10, 5)))
    with pytest.raises(cloud_io.CloudFormatError, match=r"\[n, 3\]"):
        cloud_io.read_cloud(str(tmp_path / "flat.npy"))
    cloud_io.write_pcd(str(tmp_path / "t.pcd"), sample_fields(), data="binary")
    raw = (tmp_path / "t.pcd").read_bytes()
    (tmp_path / "trunc.pcd").write_bytes(raw[:-100])
    with pytest.raises(cloud_io.CloudFormatError, match="truncated"):
        cloud_io.read_cloud(str(tmp_path / "trunc.pcd"))
    cloud_io.write_pcd(str(tmp_path / "noxyz.pcd"), {"a": np.zeros(3, np.float32), "b": np.zeros(3, np.float32)})
    with pytest.raises(cloud_io.CloudFormatError, match="no x/y/z field"):
        cloud_io.read_cloud(str(tmp_path / "noxyz.pcd"))
    (tmp_path / "junk.pcd").write_bytes(b"hello\nworld\n")
    with pytest.raises(cloud_io.CloudFormatError, match="DATA"):
        cloud_io.read_cloud(str(tmp_path / "junk.pcd"))
    (tmp_path / "x.las").write_bytes(b"")
    with pytest.raises(cloud_io.CloudFormatError, match="unknown extension"):
        cloud_io.read_cloud(str(tmp_path / "x.las"))
    with pytest.raises(cloud_io.CloudFormatError, match="no such file"):
        cloud_io.read_cloud(str(tmp_path / "missing.pcd"))


def make_cloud_msg(xyz: np.ndarray, stamp_s: float = 0.0):
    """A PointCloud2 with x y z (float32), ring (uint16), time (float64) and padding: point_step 32."""
    import rospy
    from sensor_msgs.msg import PointCloud2, PointField
    n = len(xyz)
    dtype = np.dtype({"names": ["x", "y", "z", "ring", "time"], "formats": ["<f4", "<f4", "<f4", "<u2", "<f8"],
                      "offsets": [0, 4, 8, 16, 24], "itemsize": 32})
    arr = np.zeros(n, dtype=dtype)
    arr["x"], arr["y"], arr["z"] = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    arr["ring"] = np.arange(n) % 64
    arr["time"] = np.linspace(0, 0.1, n)
    msg = PointCloud2()
    msg.header.stamp = rospy.Time.from_sec(stamp_s)
    msg.header.frame_id = "velodyne"
    msg.height, msg.width = 1, n
    msg.fields = [PointField("x", 0, PointField.FLOAT32, 1), PointField("y", 4, PointField.FLOAT32, 1),
                  PointField("z", 8, PointField.FLOAT32, 1), PointField("ring", 16, PointField.UINT16, 1),
                  PointField("time", 24, PointField.FLOAT64, 1)]
    msg.is_bigendian = False
    msg.point_step, msg.row_step = 32, 32 * n
    msg.is_dense = False
    msg.data = arr.tobytes()
    return msg


def write_bag(path: Path, clouds, topic: str = "/velodyne_points"):
    rosbag = pytest.importorskip("rosbag", reason="rosbag Python API (Debian python3-rosbag) not importable")
    import rospy
    from std_msgs.msg import String
    with rosbag.Bag(str(path), "w") as bag:
        for k, xyz in enumerate(clouds):
            bag.write(topic, make_cloud_msg(xyz, 1.0 + k), rospy.Time.from_sec(1.0 + k))
        bag.write("/chatter", String(data="hi"), rospy.Time.from_sec(1.0))


def test_bag_topic_with_extra_fields(tmp_path):
    rng = np.random.default_rng(4)
    clouds = [rng.normal(size=(100 + 10 * k, 3)).astype(np.float32) for k in range(3)]
    write_bag(tmp_path / "log.bag", clouds)
    bag = str(tmp_path / "log.bag")
    cloud = cloud_io.read_cloud(f"{bag}:/velodyne_points#1")
    np.testing.assert_array_equal(cloud.xyz, clouds[1])
    np.testing.assert_array_equal(cloud.fields["ring"], np.arange(110) % 64)
    np.testing.assert_array_equal(cloud_io.read_cloud(bag).xyz, clouds[0])  # the only PointCloud2 topic
    with pytest.raises(cloud_io.CloudFormatError, match="PointCloud2 topics: /velodyne_points"):
        cloud_io.read_cloud(f"{bag}:/nope")
    with pytest.raises(cloud_io.CloudFormatError, match="not sensor_msgs/PointCloud2"):
        cloud_io.read_cloud(f"{bag}:/chatter")
    with pytest.raises(cloud_io.CloudFormatError, match="no index 9"):
        cloud_io.read_cloud(f"{bag}:/velodyne_points#9")


def test_parse_bag_spec():
    assert cloud_io.parse_bag_spec("/a/b.bag:/points#3") == ("/a/b.bag", "/points", 3)
    assert cloud_io.parse_bag_spec("b.bag") == ("b.bag", None, 0)
    assert cloud_io.parse_bag_spec("scan.pcd") is None


def test_real_ouster_binary_compressed_pcd():
    path = DATA / "pcd" / "ouster128_000000.pcd"
    if not path.exists():
        pytest.skip(f"{path} absent (../shared/data not mounted)")
    cloud = cloud_io.read_cloud(str(path))
    assert cloud.xyz.shape == (240000, 3)
    assert set(cloud.fields) == {"x", "y", "z", "timestamp", "intensity", "ring", "azimuth"}
    assert cloud.fields["ring"].max() == 127 and cloud.fields["ring"].dtype == np.uint16
    assert np.isfinite(cloud.xyz).all()
    raw = path.read_bytes()
    pos = raw.index(b"DATA binary_compressed\n") + len(b"DATA binary_compressed\n")
    compressed, size = struct.unpack_from("<II", raw, pos)
    blob = raw[pos + 8:pos + 8 + compressed]
    assert cloud_io.lzf_decompress_py(blob, size) == cloud_io.lzf_decompress(blob, size)
