import time
from pathlib import Path

import numpy as np
import pytest

from autotrans.errors import InputError
from autotrans.interfaces import PointCloud
from autotrans.skills.perception.cloud_io import (
    LzfError,
    lzf_compress,
    lzf_decompress,
    read_cloud,
    read_pcd,
    read_pcd_header,
    read_ply,
    write_pcd,
    write_ply,
)

SHARED = Path(__file__).resolve().parents[3] / ".." / "shared"
TABLE_MUG = SHARED / "data" / "table_mug.pcd"


def _table_mug() -> Path:
    if not TABLE_MUG.exists():
        pytest.skip("../shared/data not present: table_mug.pcd is needed")
    return TABLE_MUG


def _cloud(n: int = 200, normals: bool = True, seed: int = 0) -> PointCloud:
    rng = np.random.default_rng(seed)
    points = rng.uniform(-2.0, 2.0, (n, 3))
    normal = rng.normal(size=(n, 3))
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    return PointCloud(points=points, frame="camera", viewpoints=[[0.1, -0.2, 0.3]], normals=normal if normals else None)


def _f32(values: np.ndarray) -> np.ndarray:
    return np.asarray(values, dtype=np.float32).astype(float)


def _write_raw_pcd(
    path: Path,
    fields: list[tuple[str, str, int, int]],
    table: np.ndarray,
    encoding: str,
    width: int,
    height: int,
    viewpoint: str = "0 0 0 1 0 0 0",
) -> Path:
    """Write a PCD file by hand: fields are (name, TYPE, SIZE, COUNT), table a structured array in field order."""
    head = (
        "# .PCD v0.7\nVERSION 0.7\n"
        f"FIELDS {' '.join(f[0] for f in fields)}\nSIZE {' '.join(str(f[2]) for f in fields)}\n"
        f"TYPE {' '.join(f[1] for f in fields)}\nCOUNT {' '.join(str(f[3]) for f in fields)}\n"
        f"WIDTH {width}\nHEIGHT {height}\nVIEWPOINT {viewpoint}\nPOINTS {width * height}\nDATA {encoding}\n"
    ).encode()
    names = table.dtype.names
    if encoding == "ascii":
        rows = []
        for record in table:
            values = []
            for name in names:
                values += [
                    repr(float(v)) if isinstance(v, float | np.floating) else str(v)
                    for v in np.atleast_1d(record[name]).tolist()
                ]
            rows.append(" ".join(values))
        body = ("\n".join(rows) + "\n").encode()
    elif encoding == "binary":
        body = table.tobytes()
    else:
        kept = [name for name, field in zip(names, fields, strict=True) if field[0] != "_"]
        block = b"".join(np.ascontiguousarray(table[name]).tobytes() for name in kept)
        packed = lzf_compress(block)
        body = np.array([len(packed), len(block)], dtype="<u4").tobytes() + packed
    path.write_bytes(head + body)
    return path


# --------------------------------------------------------------------------------------------------
# LZF
# --------------------------------------------------------------------------------------------------


def test_lzf_decodes_hand_made_stream_with_overlapping_and_long_references():
    # literal "abc", then a 6-byte copy from 3 back (overlapping), then a 20-byte copy from 1 back (long form).
    stream = bytes([2]) + b"abc" + bytes([(4 << 5) | 0, 2]) + bytes([(7 << 5) | 0, 20 - 2 - 7, 0])
    assert lzf_decompress(stream, 29) == b"abcabcabc" + b"c" * 20


@pytest.mark.parametrize(
    "data",
    [
        b"",
        b"x",
        b"ab",
        b"abcabcabcabc" * 500,
        b"\x00" * 70000,
        np.random.default_rng(3).bytes(5000),
        np.random.default_rng(4).integers(0, 3, 20000).astype(np.uint8).tobytes(),
    ],
)
def test_lzf_round_trip(data):
    packed = lzf_compress(data)
    assert lzf_decompress(packed, len(data)) == data


def test_lzf_compresses_repetitive_data():
    assert len(lzf_compress(b"\x00" * 70000)) < 1000
    assert len(lzf_compress(b"abcabcabcabc" * 500)) < 200


@pytest.mark.parametrize(
    "stream, size, message",
    [
        (bytes([(1 << 5) | 0, 5]), 10, "before the start"),
        (bytes([4]) + b"ab", 5, "passes the end"),
        (bytes([1]) + b"ab", 5, "expands to 2 bytes"),
        (bytes([3]) + b"abcd", 2, "past the 2 bytes"),
        (bytes([0]) + b"a" + bytes([(7 << 5)]), 20, "ends inside"),
    ],
)
def test_lzf_rejects_corrupt_streams(stream, size, message):
    with pytest.raises(LzfError, match=message):
        lzf_decompress(stream, size)


# --------------------------------------------------------------------------------------------------
# Round trips
# --------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("encoding", ["ascii", "binary", "binary_compressed"])
def test_pcd_round_trip(tmp_path, encoding):
    cloud = _cloud()
    path = tmp_path / f"c_{encoding}.pcd"
    write_pcd(path, cloud, encoding=encoding)
    back = read_cloud(path)
    assert read_pcd_header(path).data == encoding
    np.testing.assert_array_equal(back.points, _f32(cloud.points))
    np.testing.assert_array_equal(back.normals, _f32(cloud.normals))
    np.testing.assert_allclose(back.viewpoints, [[0.1, -0.2, 0.3]], atol=1e-7)
    assert back.frame == "camera"
    assert not list(tmp_path.glob(".*.tmp"))


@pytest.mark.parametrize("binary", [True, False])
def test_ply_round_trip(tmp_path, binary):
    cloud = _cloud(150)
    path = tmp_path / "c.ply"
    write_ply(path, cloud, binary=binary)
    back = read_cloud(path, frame="base")
    np.testing.assert_array_equal(back.points, _f32(cloud.points))
    np.testing.assert_array_equal(back.normals, _f32(cloud.normals))
    np.testing.assert_allclose(back.viewpoints, [[0.1, -0.2, 0.3]], atol=1e-7)
    assert back.frame == "base"


@pytest.mark.parametrize("writer", ["ascii", "binary", "binary_compressed", "ply", "ply_ascii"])
def test_multi_view_round_trip(tmp_path, writer):
    rng = np.random.default_rng(1)
    cloud = PointCloud(
        points=rng.uniform(-1, 1, (60, 3)),
        viewpoints=[[0, 0, 1], [1, 0, 1], [0, 2, 1]],
        view_index=rng.integers(0, 3, 60),
    )
    if writer.startswith("ply"):
        path = tmp_path / "m.ply"
        write_ply(path, cloud, binary=writer == "ply")
    else:
        path = tmp_path / "m.pcd"
        write_pcd(path, cloud, encoding=writer)
    back = read_cloud(path)
    np.testing.assert_allclose(back.viewpoints, cloud.viewpoints)
    np.testing.assert_array_equal(back.view_index, cloud.view_index)
    assert back.normals is None


@pytest.mark.parametrize("encoding", ["ascii", "binary", "binary_compressed"])
def test_empty_cloud_round_trip(tmp_path, encoding):
    path = tmp_path / "e.pcd"
    write_pcd(path, PointCloud(points=np.zeros((0, 3))), encoding=encoding)
    assert len(read_pcd(path)) == 0


def test_write_replaces_an_existing_file(tmp_path):
    path = tmp_path / "c.pcd"
    write_pcd(path, _cloud(10))
    write_pcd(path, _cloud(5))
    assert len(read_pcd(path)) == 5


# --------------------------------------------------------------------------------------------------
# Field sets, organized clouds, viewpoints
# --------------------------------------------------------------------------------------------------

RICH_FIELDS = [
    ("x", "F", 4, 1),
    ("y", "F", 4, 1),
    ("z", "F", 4, 1),
    ("_", "U", 1, 4),
    ("rgb", "F", 4, 1),
    ("normal_x", "F", 4, 1),
    ("normal_y", "F", 4, 1),
    ("normal_z", "F", 4, 1),
    ("intensity", "U", 2, 1),
    ("histogram", "F", 4, 3),
]


def _rich_table(width: int, height: int, nan_every: int = 0) -> np.ndarray:
    n = width * height
    dtype = np.dtype(
        [
            ("x", "<f4"),
            ("y", "<f4"),
            ("z", "<f4"),
            ("_", "u1", (4,)),
            ("rgb", "<f4"),
            ("normal_x", "<f4"),
            ("normal_y", "<f4"),
            ("normal_z", "<f4"),
            ("intensity", "<u2"),
            ("histogram", "<f4", (3,)),
        ]
    )
    table = np.zeros(n, dtype=dtype)
    index = np.arange(n, dtype=np.float32)
    table["x"], table["y"], table["z"] = index * 0.01, -index * 0.02, 1.0 + index * 0.001
    table["_"] = 7
    table["rgb"] = 1.5
    table["normal_z"] = -1.0
    table["intensity"] = np.arange(n) % 1000
    table["histogram"] = 0.25
    if nan_every:
        for axis in ("x", "y", "z"):
            table[axis][::nan_every] = np.nan
    return table


@pytest.mark.parametrize("encoding", ["ascii", "binary", "binary_compressed"])
def test_rich_field_set_with_padding_and_counts(tmp_path, encoding):
    table = _rich_table(40, 1)
    path = _write_raw_pcd(tmp_path / "rich.pcd", RICH_FIELDS, table, encoding, 40, 1)
    cloud = read_pcd(path)
    np.testing.assert_array_equal(cloud.points, np.column_stack([table["x"], table["y"], table["z"]]))
    np.testing.assert_array_equal(cloud.normals, np.tile([0.0, 0.0, -1.0], (40, 1)))


@pytest.mark.parametrize("encoding", ["ascii", "binary", "binary_compressed"])
def test_organized_cloud_drops_nan_points(tmp_path, encoding):
    table = _rich_table(8, 5, nan_every=3)
    path = _write_raw_pcd(tmp_path / "org.pcd", RICH_FIELDS, table, encoding, 8, 5)
    header = read_pcd_header(path)
    assert (header.width, header.height, header.points) == (8, 5, 40)
    cloud = read_pcd(path)
    keep = np.arange(40) % 3 != 0
    assert len(cloud) == keep.sum()
    np.testing.assert_array_equal(cloud.points[:, 2], table["z"][keep])
    assert cloud.normals is not None and len(cloud.normals) == len(cloud)


def test_nan_normals_of_kept_points_drop_all_normals(tmp_path):
    table = _rich_table(6, 1)
    table["normal_x"][2] = np.nan
    cloud = read_pcd(_write_raw_pcd(tmp_path / "n.pcd", RICH_FIELDS, table, "binary", 6, 1))
    assert len(cloud) == 6 and cloud.normals is None


def test_viewpoint_position_becomes_the_viewpoint_and_points_stay(tmp_path):
    fields = [("x", "F", 4, 1), ("y", "F", 4, 1), ("z", "F", 4, 1)]
    table = np.zeros(2, dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4")])
    table["z"] = [1.0, 2.0]
    path = _write_raw_pcd(tmp_path / "v.pcd", fields, table, "ascii", 2, 1, viewpoint="1 2 3 0 1 0 0")
    cloud = read_pcd(path)
    np.testing.assert_array_equal(cloud.viewpoints, [[1.0, 2.0, 3.0]])
    np.testing.assert_array_equal(cloud.points, [[0, 0, 1], [0, 0, 2]])
    assert read_pcd_header(path).viewpoint == (1.0, 2.0, 3.0, 0.0, 1.0, 0.0, 0.0)
    write_pcd(tmp_path / "w.pcd", cloud, viewpoint_orientation=(0.0, 0.0, 1.0, 0.0))
    assert read_pcd_header(tmp_path / "w.pcd").viewpoint == (1.0, 2.0, 3.0, 0.0, 0.0, 1.0, 0.0)


def test_old_header_without_version_count_viewpoint_and_with_columns(tmp_path):
    path = tmp_path / "old.pcd"
    path.write_text("COLUMNS x y z\nSIZE 8 8 8\nTYPE F F F\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n")
    cloud = read_pcd(path)
    np.testing.assert_array_equal(cloud.points, [[1, 2, 3], [4, 5, 6]])
    np.testing.assert_array_equal(cloud.viewpoints, [[0, 0, 0]])
    assert read_pcd_header(path).width == 2


def test_ply_big_endian_double_with_faces_and_leading_element(tmp_path):
    vertices = np.array(
        [(1.0, 2.0, 3.0, 0.0, 0.0, 1.0, 9), (4.0, 5.0, 6.0, 1.0, 0.0, 0.0, 9)],
        dtype=[("x", ">f8"), ("y", ">f8"), ("z", ">f8"), ("nx", ">f4"), ("ny", ">f4"), ("nz", ">f4"), ("red", "u1")],
    )
    head = (
        b"ply\nformat binary_big_endian 1.0\ncomment test\nelement note 1\nproperty list uchar int ids\n"
        b"element vertex 2\nproperty double x\nproperty double y\nproperty double z\nproperty float nx\n"
        b"property float ny\nproperty float nz\nproperty uchar red\nelement face 1\n"
        b"property list uchar int vertex_indices\nend_header\n"
    )
    note = bytes([2]) + np.array([5, 6], dtype=">i4").tobytes()
    face = bytes([3]) + np.array([0, 1, 0], dtype=">i4").tobytes()
    path = tmp_path / "be.ply"
    path.write_bytes(head + note + vertices.tobytes() + face)
    cloud = read_ply(path)
    np.testing.assert_array_equal(cloud.points, [[1, 2, 3], [4, 5, 6]])
    np.testing.assert_array_equal(cloud.normals, [[0, 0, 1], [1, 0, 0]])


def test_ply_ascii_with_faces_and_pcl_camera(tmp_path):
    path = tmp_path / "a.ply"
    path.write_text(
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
        "element face 1\nproperty list uchar int vertex_indices\nelement camera 1\n"
        "property float view_px\nproperty float view_py\nproperty float view_pz\nproperty float focal\n"
        "end_header\n0 0 1\n1 0 1\nnan 0 1\n3 0 1 2\n0.5 0.25 -1 2.0\n"
    )
    cloud = read_ply(path)
    np.testing.assert_array_equal(cloud.points, [[0, 0, 1], [1, 0, 1]])
    np.testing.assert_array_equal(cloud.viewpoints, [[0.5, 0.25, -1.0]])
    assert cloud.normals is None


# --------------------------------------------------------------------------------------------------
# The real scene
# --------------------------------------------------------------------------------------------------


def test_table_mug_reads_fast_and_converts(tmp_path):
    path = _table_mug()
    start = time.perf_counter()
    cloud = read_cloud(path)
    elapsed = time.perf_counter() - start
    assert len(cloud) == 104_444
    assert elapsed < 1.0
    np.testing.assert_array_equal(cloud.viewpoints, [[0.0, 0.0, 0.0]])
    assert 0.5 < np.median(cloud.points[:, 2]) < 1.2
    for encoding in ("binary", "binary_compressed"):
        converted = tmp_path / f"mug_{encoding}.pcd"
        write_pcd(converted, cloud, encoding=encoding)
        start = time.perf_counter()
        again = read_cloud(converted)
        assert time.perf_counter() - start < 1.0
        np.testing.assert_array_equal(again.points, cloud.points)


@pytest.mark.parametrize("encoding", ["binary", "binary_compressed"])
def test_table_mug_as_organized_cloud_with_holes(tmp_path, encoding):
    cloud = read_cloud(_table_mug())
    width = 480
    height = -(-len(cloud) // width) + 1  # one extra row of holes
    grid = np.full(width * height, np.nan, dtype=np.float32)
    table = np.zeros(width * height, dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4")])
    slots = np.sort(np.random.default_rng(5).choice(width * height, len(cloud), replace=False))
    for i, axis in enumerate("xyz"):
        column = grid.copy()
        column[slots] = cloud.points[:, i]
        table[axis] = column
    fields = [("x", "F", 4, 1), ("y", "F", 4, 1), ("z", "F", 4, 1)]
    path = _write_raw_pcd(tmp_path / "organized.pcd", fields, table, encoding, width, height)
    again = read_pcd(path)
    np.testing.assert_array_equal(again.points, cloud.points)


# --------------------------------------------------------------------------------------------------
# Broken files: one line each, naming the file, the place and the fix
# --------------------------------------------------------------------------------------------------

GOOD_HEAD = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\nPOINTS 2\n"


def _binary_body(n: int) -> bytes:
    return np.arange(3 * n, dtype="<f4").tobytes()


def _compressed_body(raw_size: int | None = None, cut: int = 0, corrupt: bool = False) -> bytes:
    block = _binary_body(2)
    packed = lzf_compress(block)
    if corrupt:
        packed = bytes([(1 << 5), 200]) + packed
    sizes = np.array([len(packed), raw_size if raw_size is not None else len(block)], dtype="<u4").tobytes()
    data = sizes + packed
    return data[: len(data) - cut] if cut else data


PCD_CASES = [
    ("empty", b"", "the file is empty (byte 0)"),
    ("blank", b"  \n\n", "the file is empty"),
    ("no_data", (GOOD_HEAD).encode(), "header ends without a DATA line (header line 8)"),
    ("no_fields", b"SIZE 4 4 4\nTYPE F F F\nPOINTS 1\nDATA ascii\n1 2 3\n", "no FIELDS line (header line 4"),
    ("no_size", b"FIELDS x y z\nTYPE F F F\nPOINTS 1\nDATA ascii\n1 2 3\n", "no SIZE line"),
    ("no_type", b"FIELDS x y z\nSIZE 4 4 4\nPOINTS 1\nDATA ascii\n1 2 3\n", "no TYPE line"),
    (
        "size_count",
        b"FIELDS x y z\nSIZE 4 4\nTYPE F F F\nPOINTS 1\nDATA ascii\n1 2 3\n",
        "SIZE has 2 values for 3 fields (header line 2)",
    ),
    (
        "type_count",
        b"FIELDS x y z\nSIZE 4 4 4\nTYPE F F\nPOINTS 1\nDATA ascii\n1 2 3\n",
        "TYPE has 2 values for 3 fields (header line 3)",
    ),
    (
        "count_word",
        b"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 one 1\nPOINTS 1\nDATA ascii\n1 2 3\n",
        "COUNT holds a non-integer (header line 4)",
    ),
    (
        "bad_type",
        b"FIELDS x y z\nSIZE 4 4 2\nTYPE F F F\nPOINTS 1\nDATA ascii\n1 2 3\n",
        "field 'z' has TYPE F with SIZE 2 (header line 2)",
    ),
    (
        "zero_count",
        b"FIELDS x y z w\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 0\nPOINTS 1\nDATA ascii\n1 2 3\n",
        "field 'w' has COUNT 0 (header line 4)",
    ),
    ("no_z", b"FIELDS x y\nSIZE 4 4\nTYPE F F\nPOINTS 1\nDATA ascii\n1 2\n", "FIELDS has no 'z' field (header line 1)"),
    (
        "x_count",
        b"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 2 1 1\nPOINTS 1\nDATA ascii\n1 1 2 3\n",
        "field 'x' has COUNT 2 (header line 4)",
    ),
    (
        "no_width",
        b"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nDATA ascii\n1 2 3\n",
        "neither WIDTH nor POINTS (header line 4",
    ),
    (
        "bad_width",
        b"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH -3\nDATA ascii\n1 2 3\n",
        "WIDTH must be one non-negative whole number (header line 4)",
    ),
    (
        "points_mismatch",
        b"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 2\nPOINTS 3\nDATA ascii\n",
        "POINTS is 3 but WIDTH x HEIGHT is 2 x 2 = 4 (header line 6)",
    ),
    (
        "viewpoint",
        (GOOD_HEAD + "VIEWPOINT 0 0 0 1 0 0\nDATA ascii\n1 2 3\n4 5 6\n").encode(),
        "VIEWPOINT must be 7 numbers tx ty tz qw qx qy qz (header line 9)",
    ),
    ("unknown_data", (GOOD_HEAD + "DATA zipped\n").encode(), "unknown DATA kind 'zipped' (header line 9)"),
    ("unknown_key", b"FIELDS x y z\nCOLOR red\n", "unknown header key 'COLOR' (header line 2)"),
    (
        "ascii_word",
        (GOOD_HEAD + "DATA ascii\n1 2 3\n4 five 6\n").encode(),
        "'five' is not a number (point 1, file line 11)",
    ),
    (
        "ascii_short_line",
        (GOOD_HEAD + "DATA ascii\n1 2 3\n4 5\n").encode(),
        "2 values where the fields need 3 (point 1, file line 11)",
    ),
    ("ascii_truncated", (GOOD_HEAD + "DATA ascii\n1 2 3\n").encode(), "truncated: 1 of 2 points (point 1)"),
    (
        "ascii_extra",
        (GOOD_HEAD + "DATA ascii\n1 2 3\n4 5 6\n7 8 9\n").encode(),
        "more data lines than the 2 points the header announces (point 2, file line 12)",
    ),
    (
        "binary_truncated",
        (GOOD_HEAD + "DATA binary\n").encode() + _binary_body(2)[:20],
        "binary data is truncated: 20 bytes for 2 points of 12 bytes (point 1)",
    ),
    (
        "compressed_no_sizes",
        (GOOD_HEAD + "DATA binary_compressed\n").encode() + b"\x01\x00",
        "truncated before its two size words (header line 9, after DATA)",
    ),
    (
        "compressed_size_mismatch",
        (GOOD_HEAD + "DATA binary_compressed\n").encode() + _compressed_body(raw_size=99),
        "LZF block says it holds 99 bytes but 2 points of these fields need 24 (header line 9, after DATA)",
    ),
    (
        "compressed_truncated",
        (GOOD_HEAD + "DATA binary_compressed\n").encode() + _compressed_body(cut=3),
        "compressed data is truncated",
    ),
    (
        "compressed_corrupt",
        (GOOD_HEAD + "DATA binary_compressed\n").encode() + _compressed_body(corrupt=True),
        "LZF block is corrupt: a back reference points before the start",
    ),
]


@pytest.mark.parametrize("name, content, message", PCD_CASES, ids=[case[0] for case in PCD_CASES])
def test_broken_pcd_files(tmp_path, name, content, message):
    path = tmp_path / f"{name}.pcd"
    path.write_bytes(content)
    with pytest.raises(InputError) as caught:
        read_cloud(path)
    text = str(caught.value)
    assert "\n" not in text
    assert text.startswith(f"{path}: ")
    assert message in text
    assert "; " in text


PLY_HEAD = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n"

PLY_CASES = [
    ("empty", b"", "the file is empty (byte 0)"),
    ("not_ply", b"PLY?\n", "the first line is not 'ply' (header line 1)"),
    ("no_end", b"ply\nformat ascii 1.0\nelement vertex 1\n", "no end_header line (header line 4)"),
    ("no_format", b"ply\nelement vertex 1\nproperty float x\nend_header\n", "no format line (header line 2)"),
    (
        "bad_format",
        b"ply\nformat binary_middle_endian 1.0\nend_header\n",
        "unknown PLY format 'binary_middle_endian' (header line 2)",
    ),
    ("bad_element", b"ply\nformat ascii 1.0\nelement vertex many\nend_header\n", "bad element line"),
    (
        "bad_property",
        b"ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n",
        "bad property line 'property quad x' (header line 4)",
    ),
    (
        "orphan_property",
        b"ply\nformat ascii 1.0\nproperty float x\nend_header\n",
        "a property before any element (header line 3)",
    ),
    ("unknown_line", b"ply\nformat ascii 1.0\nbanana\nend_header\n", "unknown header line 'banana' (header line 3)"),
    (
        "no_vertex",
        b"ply\nformat ascii 1.0\nelement face 0\nproperty list uchar int v\nend_header\n",
        "no vertex element",
    ),
    (
        "no_y",
        b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float z\nend_header\n0 0\n",
        "the vertex element has no 'y' property (header line 3)",
    ),
    (
        "vertex_list",
        b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
        b"property list uchar int n\nend_header\n",
        "the vertex element has a list property (header line 3)",
    ),
    ("ascii_word", (PLY_HEAD + "0 0 0\n1 one 1\n").encode(), "'one' is not a number (vertex 1, file line 9)"),
    ("ascii_short", (PLY_HEAD + "0 0 0\n1 1\n").encode(), "2 values where the vertex properties need 3 (vertex 1"),
    ("ascii_truncated", (PLY_HEAD + "0 0 0\n").encode(), "truncated: 1 of 2 vertex rows (vertex 1)"),
    (
        "binary_truncated",
        PLY_HEAD.replace("ascii", "binary_little_endian").encode() + b"\x00" * 13,
        "binary data is truncated: 2 vertex rows of 12 bytes do not fit in 13 bytes (vertex 1)",
    ),
]


@pytest.mark.parametrize("name, content, message", PLY_CASES, ids=[case[0] for case in PLY_CASES])
def test_broken_ply_files(tmp_path, name, content, message):
    path = tmp_path / f"{name}.ply"
    path.write_bytes(content)
    with pytest.raises(InputError) as caught:
        read_cloud(path)
    text = str(caught.value)
    assert "\n" not in text
    assert text.startswith(f"{path}: ")
    assert message in text
    assert "; " in text


def test_unknown_suffix_and_missing_file(tmp_path):
    with pytest.raises(InputError, match=r"unknown point-cloud format '\.xyz'.*give a \.pcd or \.ply"):
        read_cloud(tmp_path / "c.xyz")
    with pytest.raises(InputError, match="cannot read the file"):
        read_cloud(tmp_path / "missing.pcd")


def test_view_index_out_of_range_is_refused(tmp_path):
    path = tmp_path / "v.pcd"
    path.write_text(
        "# autotrans-viewpoints 1 1 1\nFIELDS x y z view\nSIZE 4 4 4 4\nTYPE F F F U\nPOINTS 2\n"
        "DATA ascii\n0 0 1 0\n0 0 2 5\n"
    )
    with pytest.raises(InputError, match=r"names a viewpoint that does not exist \(point 1\)"):
        read_pcd(path)


def test_write_rejects_bad_arguments(tmp_path):
    with pytest.raises(ValueError, match="encoding"):
        write_pcd(tmp_path / "c.pcd", _cloud(3), encoding="zip")
    with pytest.raises(ValueError, match="qw"):
        write_pcd(tmp_path / "c.pcd", _cloud(3), viewpoint_orientation=(1.0, 0.0))
