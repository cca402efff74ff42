"""Point-cloud files: PCL's PCD (ascii, binary, binary_compressed) and PLY (ascii and binary).

Reading gives an :class:`autotrans.interfaces.PointCloud`; only positions, normals and viewpoints are kept (colour,
intensity and other fields are read past). Non-finite points (the NaN holes of organized clouds) are dropped.

Viewpoints. A PCD file's ``VIEWPOINT tx ty tz qw qx qy qz`` is the sensor's pose as PCL stores it
(``sensor_origin_``, ``sensor_orientation_``). PCL's loaders leave the points as they are in the file, and PCL's
normal estimation takes the origin, in the points' frame, as the point normals face; we do the same: the points
are not moved, ``(tx, ty, tz)`` becomes the cloud's single viewpoint and the orientation describes only how the
sensor is turned (see :func:`read_pcd_header` to get it). A PLY file's viewpoints are PCL's ``camera`` element
(``view_px view_py view_pz``); without one the viewpoint is the origin.

Clouds seen from several cameras (``len(cloud.viewpoints) > 1``) are written with a per-point ``view`` field
(PCD field / PLY vertex property, unsigned 32-bit) holding ``view_index``; PCD keeps the extra viewpoints in an
``# autotrans-viewpoints`` comment line (other readers skip comments), PLY as further ``camera`` rows.

Values are written as 32-bit floats, as PCL's point types hold them, so a write/read round trip keeps each
coordinate to float32 precision.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from autotrans.errors import InputError
from autotrans.files import write_atomic
from autotrans.interfaces import PointCloud

PCD_ENCODINGS = ("ascii", "binary", "binary_compressed")
_VIEWS_COMMENT = "# autotrans-viewpoints"
_NORMAL_FIELDS = ("normal_x", "normal_y", "normal_z")
_PLY_NORMALS = ("nx", "ny", "nz")
_PLY_VIEWPOINT = ("view_px", "view_py", "view_pz")


def read_cloud(path: str | Path, frame: str = "camera") -> PointCloud:
    """Read a point-cloud file, choosing the format by its suffix (``.pcd`` or ``.ply``).

    Args:
        path: the file.
        frame: the name of the frame the file's points are in.

    Raises:
        InputError: for an unknown suffix, an unreadable file or a broken one.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".pcd":
        return read_pcd(path, frame)
    if suffix == ".ply":
        return read_ply(path, frame)
    raise InputError(
        f"{path}: unknown point-cloud format {suffix or '(no suffix)'!r} (file name); give a .pcd or .ply file"
    )


def _read_bytes(path: Path) -> bytes:
    try:
        raw = path.read_bytes()
    except OSError as error:
        raise InputError(f"{path}: cannot read the file ({error.strerror}) (file); check the path") from None
    if not raw.strip():
        raise InputError(f"{path}: the file is empty (byte 0); write a point cloud with a header and points")
    return raw


def _assemble(
    path: Path,
    xyz: np.ndarray,
    normals: np.ndarray | None,
    viewpoints: np.ndarray,
    view_index: np.ndarray | None,
    frame: str,
) -> PointCloud:
    """Drop non-finite points and build the cloud; normals are all-or-nothing (see read_pcd)."""
    xyz = np.asarray(xyz, dtype=float).reshape(-1, 3)
    keep = np.isfinite(xyz).all(axis=1)
    xyz = xyz[keep]
    if normals is not None:
        normals = np.asarray(normals, dtype=float).reshape(-1, 3)[keep]
        if not np.isfinite(normals).all():
            normals = None
    if view_index is not None:
        view_index = np.asarray(view_index).reshape(-1)[keep]
        if len(view_index) and (view_index.min() < 0 or view_index.max() >= len(viewpoints)):
            bad = int(np.flatnonzero((view_index < 0) | (view_index >= len(viewpoints)))[0])
            raise InputError(
                f"{path}: the view field names a viewpoint that does not exist (point {bad}); "
                f"use indices below {len(viewpoints)} or drop the field"
            )
    if view_index is None:
        return PointCloud(points=xyz, frame=frame, viewpoints=viewpoints, normals=normals)
    return PointCloud(points=xyz, frame=frame, viewpoints=viewpoints, view_index=view_index, normals=normals)


# --------------------------------------------------------------------------------------------------
# LZF
# --------------------------------------------------------------------------------------------------
# PCD's binary_compressed blocks are liblzf streams. The PyPI bindings (lzf, lzf-python) are either
# unmaintained or not a project dependency, so this is a small codec of our own. The stream is a
# sequence of chunks: a control byte c < 32 is followed by c + 1 literal bytes; otherwise the top three
# bits are a length (7 = read one more length byte and add it), the low five bits and the next byte
# are a distance, and length + 2 bytes are copied from distance + 1 bytes back (maybe overlapping).

_LZF_MAX_DISTANCE = 8192
_LZF_MAX_MATCH = 264
_LZF_MAX_LITERAL = 32


class LzfError(ValueError):
    """A corrupt LZF stream."""


def lzf_decompress(data: bytes, size: int) -> bytes:
    """Decode an LZF stream that must expand to exactly ``size`` bytes.

    Raises:
        LzfError: when the stream is corrupt or expands to another size.
    """
    out = bytearray(size)
    ip, op, n = 0, 0, len(data)
    while ip < n:
        ctrl = data[ip]
        ip += 1
        if ctrl < 32:
            run = ctrl + 1
            if ip + run > n:
                raise LzfError(f"a literal run of {run} bytes passes the end of the stream at byte {ip}")
            if op + run > size:
                raise LzfError(f"the data expands past the {size} bytes announced")
            out[op : op + run] = data[ip : ip + run]
            ip += run
            op += run
            continue
        length = ctrl >> 5
        if length == 7:
            if ip >= n:
                raise LzfError("the stream ends inside a back reference")
            length += data[ip]
            ip += 1
        if ip >= n:
            raise LzfError("the stream ends inside a back reference")
        ref = op - ((ctrl & 0x1F) << 8) - data[ip] - 1
        ip += 1
        length += 2
        if ref < 0:
            raise LzfError(f"a back reference points before the start of the data at byte {ip}")
        if op + length > size:
            raise LzfError(f"the data expands past the {size} bytes announced")
        if ref + length <= op:
            out[op : op + length] = out[ref : ref + length]
        else:
            # Overlapping copy: the source repeats with period op - ref.
            period = bytes(out[ref:op])
            out[op : op + length] = (period * (length // len(period) + 1))[:length]
        op += length
    if op != size:
        raise LzfError(f"the data expands to {op} bytes, not the {size} announced")
    return bytes(out)


def lzf_compress(data: bytes) -> bytes:
    """Encode bytes as an LZF stream that :func:`lzf_decompress` (and liblzf) decodes.

    The most recent earlier occurrence of every 3-byte sequence is found with numpy first, so the
    Python loop runs once per back reference rather than once per byte.
    """
    n = len(data)
    out = bytearray()

    def literals(start: int, stop: int) -> None:
        for chunk in range(start, stop, _LZF_MAX_LITERAL):
            end = min(chunk + _LZF_MAX_LITERAL, stop)
            out.append(end - chunk - 1)
            out.extend(data[chunk:end])

    if n < 3:
        literals(0, n)
        return bytes(out)
    buf = np.frombuffer(data, dtype=np.uint8).astype(np.uint32)
    keys = (buf[:-2] << 16) | (buf[1:-1] << 8) | buf[2:]
    order = np.argsort(keys, kind="stable")
    same = keys[order[1:]] == keys[order[:-1]]
    previous = np.full(n - 2, -1, dtype=np.int64)
    previous[order[1:][same]] = order[:-1][same]
    distance = np.arange(n - 2) - previous
    candidates = np.flatnonzero((previous >= 0) & (distance <= _LZF_MAX_DISTANCE)).tolist()
    previous_list = previous.tolist()
    i, j = 0, 0
    while True:
        j = bisect.bisect_left(candidates, i, j)
        if j >= len(candidates):
            break
        p = candidates[j]
        ref = previous_list[p]
        limit = min(_LZF_MAX_MATCH, n - p)
        length = 3
        while length < limit and data[ref + length] == data[p + length]:
            length += 1
        literals(i, p)
        offset = p - ref - 1
        code = length - 2
        if code < 7:
            out += bytes(((code << 5) | (offset >> 8), offset & 0xFF))
        else:
            out += bytes(((7 << 5) | (offset >> 8), code - 7, offset & 0xFF))
        i = p + length
    literals(i, n)
    return bytes(out)


# --------------------------------------------------------------------------------------------------
# PCD
# --------------------------------------------------------------------------------------------------

_PCD_KEYS = ("VERSION", "FIELDS", "COLUMNS", "SIZE", "TYPE", "COUNT", "WIDTH", "HEIGHT", "VIEWPOINT", "POINTS", "DATA")
_PCD_TYPES = {
    ("F", 4): "<f4",
    ("F", 8): "<f8",
    ("I", 1): "i1",
    ("I", 2): "<i2",
    ("I", 4): "<i4",
    ("I", 8): "<i8",
    ("U", 1): "u1",
    ("U", 2): "<u2",
    ("U", 4): "<u4",
    ("U", 8): "<u8",
}


@dataclass(frozen=True)
class PcdField:
    """One PCD field: its name, bytes per value, type letter (F, I, U) and values per point."""

    name: str
    size: int
    type: str
    count: int

    @property
    def dtype(self) -> np.dtype:
        """The numpy type of one value (little endian, as PCL writes)."""
        return np.dtype(_PCD_TYPES[(self.type, self.size)])

    @property
    def is_padding(self) -> bool:
        """Whether this is a padding field (``_``), whose values mean nothing."""
        return self.name == "_"


@dataclass(frozen=True)
class PcdHeader:
    """A parsed PCD header.

    Attributes:
        version: the VERSION value ("" when absent).
        fields: the fields in file order.
        width: WIDTH (points per row).
        height: HEIGHT (rows; 1 for an unorganized cloud).
        points: POINTS (width * height).
        viewpoint: VIEWPOINT as (tx, ty, tz, qw, qx, qy, qz).
        data: "ascii", "binary" or "binary_compressed".
        data_offset: byte offset of the data after the DATA line.
        data_line: the file line number of the DATA line.
        extra_viewpoints: (K, 3) viewpoints beyond the first, from an ``# autotrans-viewpoints`` comment.
    """

    version: str
    fields: tuple[PcdField, ...]
    width: int
    height: int
    points: int
    viewpoint: tuple[float, ...]
    data: str
    data_offset: int
    data_line: int
    extra_viewpoints: np.ndarray

    def field(self, name: str) -> PcdField | None:
        """The field of that name, if the file has one."""
        return next((f for f in self.fields if f.name == name), None)

    def require_field(self, name: str) -> PcdField:
        """The field of that name, which the caller knows the file has."""
        found = self.field(name)
        if found is None:
            raise KeyError(f"the PCD header has no field {name!r}")
        return found

    def columns(self) -> dict[str, int]:
        """The first value column of each named field in a point's flat list of values."""
        out: dict[str, int] = {}
        column = 0
        for f in self.fields:
            if not f.is_padding and f.name not in out:
                out[f.name] = column
            column += f.count
        return out


def _parse_pcd_header(path: Path, raw: bytes) -> PcdHeader:
    entries: dict[str, tuple[list[str], int]] = {}
    extra_views: list[float] = []
    pos, line_no = 0, 0
    while True:
        if pos >= len(raw):
            raise InputError(
                f"{path}: the header ends without a DATA line (header line {line_no}); "
                "end the header with 'DATA ascii', 'DATA binary' or 'DATA binary_compressed'"
            )
        end = raw.find(b"\n", pos)
        end = len(raw) if end < 0 else end
        line = raw[pos:end].decode("latin-1").strip()
        pos = end + 1
        line_no += 1
        if not line:
            continue
        if line.startswith("#"):
            if line.startswith(_VIEWS_COMMENT):
                try:
                    extra_views = [float(v) for v in line[len(_VIEWS_COMMENT) :].split()]
                except ValueError:
                    raise InputError(
                        f"{path}: the viewpoints comment holds a non-number (header line {line_no}); "
                        "write x y z per extra viewpoint"
                    ) from None
                if len(extra_views) % 3:
                    raise InputError(
                        f"{path}: the viewpoints comment holds {len(extra_views)} numbers "
                        f"(header line {line_no}); write three (x y z) per extra viewpoint"
                    )
            continue
        key, *values = line.split()
        key = key.upper()
        if key not in _PCD_KEYS:
            raise InputError(
                f"{path}: unknown header key {key[:40]!r} (header line {line_no}); a PCD header holds "
                "VERSION, FIELDS, SIZE, TYPE, COUNT, WIDTH, HEIGHT, VIEWPOINT, POINTS and DATA"
            )
        if key == "COLUMNS":  # the name FIELDS had before PCD v0.6
            key = "FIELDS"
        entries[key] = (values, line_no)
        if key == "DATA":
            break
    data_values, data_line = entries["DATA"]
    for required in ("FIELDS", "SIZE", "TYPE"):
        if required not in entries:
            raise InputError(
                f"{path}: the header has no {required} line (header line {data_line}, before DATA); "
                f"add {required} before DATA"
            )
    names, fields_line = entries["FIELDS"]
    if not names:
        raise InputError(f"{path}: FIELDS names no field (header line {fields_line}); list the fields, e.g. x y z")

    def integers(key: str, default: int | None = None) -> list[int]:
        if key not in entries:
            return [default] * len(names) if default is not None else []
        values, line = entries[key]
        try:
            numbers = [int(v) for v in values]
        except ValueError:
            raise InputError(f"{path}: {key} holds a non-integer (header line {line}); write whole numbers") from None
        if len(numbers) != len(names):
            raise InputError(
                f"{path}: {key} has {len(numbers)} values for {len(names)} fields (header line {line}); "
                f"give one per field of FIELDS"
            )
        return numbers

    sizes, counts = integers("SIZE"), integers("COUNT", default=1)
    types, types_line = entries["TYPE"]
    if len(types) != len(names):
        raise InputError(
            f"{path}: TYPE has {len(types)} values for {len(names)} fields (header line {types_line}); "
            "give one per field of FIELDS"
        )
    fields = []
    for name, size, kind, count in zip(names, sizes, types, counts, strict=True):
        kind = kind.upper()
        if (kind, size) not in _PCD_TYPES:
            raise InputError(
                f"{path}: field {name!r} has TYPE {kind} with SIZE {size} "
                f"(header line {entries['SIZE'][1]}); use F 4/8, I or U 1/2/4/8"
            )
        if count < 1:
            raise InputError(
                f"{path}: field {name!r} has COUNT {count} (header line {entries['COUNT'][1]}); give at least 1"
            )
        fields.append(PcdField(name, size, kind, count))
    for axis in ("x", "y", "z"):
        field = next((f for f in fields if f.name == axis), None)
        if field is None:
            raise InputError(
                f"{path}: FIELDS has no {axis!r} field (header line {fields_line}); a point cloud needs x, y and z"
            )
        if field.count != 1:
            raise InputError(
                f"{path}: field {axis!r} has COUNT {field.count} (header line {entries['COUNT'][1]}); "
                "positions take one value per axis"
            )

    def scalar(key: str) -> int | None:
        if key not in entries:
            return None
        values, line = entries[key]
        if len(values) != 1 or not values[0].isdigit():
            raise InputError(
                f"{path}: {key} must be one non-negative whole number (header line {line}); fix it, e.g. '{key} 1'"
            )
        return int(values[0])

    width, height, points = scalar("WIDTH"), scalar("HEIGHT"), scalar("POINTS")
    height = 1 if height is None else height
    if width is None and points is None:
        raise InputError(
            f"{path}: the header has neither WIDTH nor POINTS (header line {data_line}, before DATA); "
            "add 'WIDTH n', 'HEIGHT 1' and 'POINTS n'"
        )
    if width is None:
        assert points is not None
        width = points // height if height else 0
    if points is None:
        points = width * height
    if points != width * height:
        points_line = entries["POINTS"][1] if "POINTS" in entries else data_line
        raise InputError(
            f"{path}: POINTS is {points} but WIDTH x HEIGHT is {width} x {height} = {width * height} "
            f"(header line {points_line}); make POINTS equal WIDTH x HEIGHT"
        )
    viewpoint: tuple[float, ...] = (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
    if "VIEWPOINT" in entries:
        values, viewpoint_line = entries["VIEWPOINT"]
        try:
            numbers = tuple(float(v) for v in values)
        except ValueError:
            numbers = ()
        if len(numbers) != 7 or not all(math.isfinite(v) for v in numbers):
            raise InputError(
                f"{path}: VIEWPOINT must be 7 numbers tx ty tz qw qx qy qz (header line {viewpoint_line}); "
                "e.g. 'VIEWPOINT 0 0 0 1 0 0 0'"
            )
        viewpoint = numbers
    if len(data_values) != 1 or data_values[0].lower() not in PCD_ENCODINGS:
        kind = " ".join(data_values) or "(nothing)"
        raise InputError(
            f"{path}: unknown DATA kind {kind[:40]!r} (header line {data_line}); use ascii, binary or binary_compressed"
        )
    version = entries["VERSION"][0][0] if entries.get("VERSION", ([], 0))[0] else ""
    return PcdHeader(
        version=version,
        fields=tuple(fields),
        width=width,
        height=height,
        points=points,
        viewpoint=viewpoint,
        data=data_values[0].lower(),
        data_offset=pos,
        data_line=data_line,
        extra_viewpoints=np.asarray(extra_views, dtype=float).reshape(-1, 3),
    )


def read_pcd_header(path: str | Path) -> PcdHeader:
    """Read and check a PCD file's header only (to get the viewpoint orientation, say).

    Raises:
        InputError: when the file is unreadable or the header is broken.
    """
    path = Path(path)
    return _parse_pcd_header(path, _read_bytes(path))


def read_pcd(path: str | Path, frame: str = "camera") -> PointCloud:
    """Read a PCD file (PCL's format, v0.7 and older headers; ascii, binary or binary_compressed data).

    Positions come from x, y, z; normals from normal_x, normal_y, normal_z when all three are present (and
    are dropped altogether if a kept point has a non-finite normal, so a cloud's normals are all-or-nothing);
    padding (``_``) and other fields are read past. Non-finite points are dropped.

    Args:
        path: the file.
        frame: the name of the frame the file's points are in.

    Raises:
        InputError: naming the file, the header line or point, and the fix, when the file is broken.
    """
    path = Path(path)
    raw = _read_bytes(path)
    header = _parse_pcd_header(path, raw)
    names = ["x", "y", "z"]
    has_normals = all(header.field(n) is not None for n in _NORMAL_FIELDS)
    if has_normals:
        names += list(_NORMAL_FIELDS)
    multi_view = len(header.extra_viewpoints) > 0 and header.field("view") is not None
    if multi_view:
        names.append("view")
    if header.data == "ascii":
        columns = _pcd_ascii(path, raw, header, names)
    elif header.data == "binary":
        columns = _pcd_binary(path, raw, header, names)
    else:
        columns = _pcd_compressed(path, raw, header, names)
    viewpoints = np.vstack([np.asarray(header.viewpoint[:3], dtype=float)[None], header.extra_viewpoints])
    xyz = np.column_stack([columns["x"], columns["y"], columns["z"]])
    normals = np.column_stack([columns[n] for n in _NORMAL_FIELDS]) if has_normals else None
    view_index = columns["view"].astype(np.int64) if multi_view else None
    if not multi_view:
        viewpoints = viewpoints[:1]
    return _assemble(path, xyz, normals, viewpoints, view_index, frame)


def _pcd_ascii(path: Path, raw: bytes, header: PcdHeader, names: list[str]) -> dict[str, np.ndarray]:
    per_point = sum(f.count for f in header.fields)
    text = raw[header.data_offset :].decode("latin-1")
    tokens = text.split()
    try:
        values = np.array(tokens, dtype=float)
    except ValueError:
        values = None
    if values is None or len(values) != per_point * header.points:
        _explain_ascii(path, text, header, per_point)
    assert values is not None
    table = values.reshape(header.points, per_point)
    columns = header.columns()
    # Store each value as its field's type, as PCL does, so ascii and binary copies of a cloud read alike.
    return {name: table[:, columns[name]].astype(header.require_field(name).dtype) for name in names}


def _explain_ascii(path: Path, text: str, header: PcdHeader, per_point: int) -> None:
    """Find the first bad data line (only on the error path, so a Python loop is fine) and raise."""
    point = 0
    for offset, line in enumerate(text.splitlines()):
        tokens = line.split()
        if not tokens:
            continue
        file_line = header.data_line + 1 + offset
        if point >= header.points:
            raise InputError(
                f"{path}: more data lines than the {header.points} points the header announces "
                f"(point {point}, file line {file_line}); fix POINTS/WIDTH or remove the extra lines"
            )
        if len(tokens) != per_point:
            raise InputError(
                f"{path}: {len(tokens)} values where the fields need {per_point} (point {point}, "
                f"file line {file_line}); write one value per field and COUNT on each line"
            )
        for token in tokens:
            try:
                float(token)
            except ValueError:
                raise InputError(
                    f"{path}: {token[:30]!r} is not a number (point {point}, file line {file_line}); "
                    "write plain decimal numbers (nan for missing values)"
                ) from None
        point += 1
    raise InputError(
        f"{path}: the data is truncated: {point} of {header.points} points (point {point}); "
        "write the missing points or fix POINTS/WIDTH/HEIGHT"
    )


def _pcd_record(header: PcdHeader) -> np.dtype:
    """The numpy record of one binary point; padding fields get names of their own."""
    layout = []
    for index, f in enumerate(header.fields):
        name = f"_pad{index}" if f.is_padding or any(g.name == f.name for g in header.fields[:index]) else f.name
        layout.append((name, f.dtype) if f.count == 1 else (name, f.dtype, (f.count,)))
    return np.dtype(layout)


def _pcd_binary(path: Path, raw: bytes, header: PcdHeader, names: list[str]) -> dict[str, np.ndarray]:
    record = _pcd_record(header)
    available = len(raw) - header.data_offset
    if available < record.itemsize * header.points:
        raise InputError(
            f"{path}: the binary data is truncated: {available} bytes for {header.points} points of "
            f"{record.itemsize} bytes (point {available // record.itemsize}); "
            "write the whole file or fix POINTS/WIDTH/HEIGHT"
        )
    table = np.frombuffer(raw, dtype=record, count=header.points, offset=header.data_offset)
    return {name: table[name] for name in names}


def _pcd_compressed(path: Path, raw: bytes, header: PcdHeader, names: list[str]) -> dict[str, np.ndarray]:
    start = header.data_offset
    where = f"header line {header.data_line}, after DATA"
    if len(raw) - start < 8:
        raise InputError(
            f"{path}: the compressed data is truncated before its two size words ({where}); write the whole file"
        )
    compressed_size, raw_size = (int(v) for v in np.frombuffer(raw, dtype="<u4", count=2, offset=start))
    fields = [f for f in header.fields if not f.is_padding]  # PCL leaves padding out of the compressed block
    expected = header.points * sum(f.size * f.count for f in fields)
    if raw_size != expected:
        raise InputError(
            f"{path}: the LZF block says it holds {raw_size} bytes but {header.points} points of these "
            f"fields need {expected} ({where}); rewrite the file, it does not match its header"
        )
    block = raw[start + 8 : start + 8 + compressed_size]
    if len(block) < compressed_size:
        raise InputError(
            f"{path}: the compressed data is truncated: {len(block)} of {compressed_size} bytes "
            f"({where}); write the whole file"
        )
    try:
        data = lzf_decompress(block, raw_size) if raw_size else b""
    except LzfError as error:
        raise InputError(f"{path}: the LZF block is corrupt: {error} ({where}); rewrite the file") from None
    out: dict[str, np.ndarray] = {}
    offset = 0
    for f in fields:
        if f.name in names and f.name not in out:
            values = np.frombuffer(data, dtype=f.dtype, count=header.points * f.count, offset=offset)
            out[f.name] = values.reshape(header.points, f.count)[:, 0]
        offset += header.points * f.size * f.count
    return out


def write_pcd(
    path: str | Path,
    cloud: PointCloud,
    encoding: str = "binary",
    viewpoint_orientation: Sequence[float] = (1.0, 0.0, 0.0, 0.0),
) -> None:
    """Write a cloud as a PCD v0.7 file (fields x y z, normal_x normal_y normal_z when it has normals).

    Args:
        path: the file; replaced atomically.
        cloud: the cloud.
        encoding: "ascii", "binary" or "binary_compressed".
        viewpoint_orientation: the sensor orientation (qw, qx, qy, qz) for the VIEWPOINT line.

    Raises:
        ValueError: for an unknown encoding or an orientation that is not four numbers.
    """
    if encoding not in PCD_ENCODINGS:
        raise ValueError(f"encoding must be one of {PCD_ENCODINGS}, not {encoding!r}")
    orientation = [float(v) for v in viewpoint_orientation]
    if len(orientation) != 4:
        raise ValueError("viewpoint_orientation must be (qw, qx, qy, qz)")
    columns: list[tuple[str, np.ndarray]] = [(axis, cloud.points[:, i]) for i, axis in enumerate("xyz")]
    if cloud.normals is not None:
        columns += [(name, cloud.normals[:, i]) for i, name in enumerate(_NORMAL_FIELDS)]
    multi_view = len(cloud.viewpoints) > 1
    if multi_view:
        assert cloud.view_index is not None
        columns.append(("view", cloud.view_index))
    kinds = [("U", "<u4") if name == "view" else ("F", "<f4") for name, _ in columns]
    n = len(cloud)
    lines = ["# .PCD v0.7 - Point Cloud Data file format"]
    if multi_view:
        lines.append(_VIEWS_COMMENT + " " + " ".join(f"{v:.9g}" for v in cloud.viewpoints[1:].reshape(-1)))
    viewpoint = [*cloud.viewpoints[0].tolist(), *orientation]
    lines += [
        "VERSION 0.7",
        "FIELDS " + " ".join(name for name, _ in columns),
        "SIZE " + " ".join("4" for _ in columns),
        "TYPE " + " ".join(kind for kind, _ in kinds),
        "COUNT " + " ".join("1" for _ in columns),
        f"WIDTH {n}",
        "HEIGHT 1",
        "VIEWPOINT " + " ".join(f"{v:.9g}" for v in viewpoint),
        f"POINTS {n}",
        f"DATA {encoding}",
    ]
    head = ("\n".join(lines) + "\n").encode("ascii")
    if encoding == "ascii":
        # float32 first, then 9 significant digits: enough to read back the very same float32.
        arrays = [values.astype(np.uint32 if name == "view" else np.float32).tolist() for name, values in columns]
        pattern = " ".join("%d" if name == "view" else "%.9g" for name, _ in columns) + "\n"
        body = "".join(pattern % row for row in zip(*arrays, strict=True)).encode("ascii")
    else:
        record = np.dtype([(name, dtype) for (name, _), (_, dtype) in zip(columns, kinds, strict=True)])
        table = np.empty(n, dtype=record)
        for name, values in columns:
            table[name] = values
        if encoding == "binary":
            body = table.tobytes()
        else:
            block = b"".join(np.ascontiguousarray(table[name]).tobytes() for name, _ in columns)
            packed = lzf_compress(block)
            body = np.array([len(packed), len(block)], dtype="<u4").tobytes() + packed
    write_atomic(path, head + body)


# --------------------------------------------------------------------------------------------------
# PLY
# --------------------------------------------------------------------------------------------------

_PLY_TYPES = {
    "char": "i1",
    "int8": "i1",
    "uchar": "u1",
    "uint8": "u1",
    "short": "i2",
    "int16": "i2",
    "ushort": "u2",
    "uint16": "u2",
    "int": "i4",
    "int32": "i4",
    "uint": "u4",
    "uint32": "u4",
    "float": "f4",
    "float32": "f4",
    "double": "f8",
    "float64": "f8",
}
_PLY_FORMATS = {"ascii": "", "binary_little_endian": "<", "binary_big_endian": ">"}


@dataclass
class _PlyElement:
    name: str
    count: int
    line: int
    properties: list[tuple[str, str, str | None]]  # (name, value type, list count type or None)

    def is_fixed(self) -> bool:
        return all(count is None for _, _, count in self.properties)


def _parse_ply_header(path: Path, raw: bytes) -> tuple[str, list[_PlyElement], int, int]:
    """The format, the elements, the byte offset of the body and the line count of the header."""
    marker = raw.find(b"end_header")
    if not raw.startswith(b"ply"):
        raise InputError(
            f"{path}: not a PLY file: the first line is not 'ply' (header line 1); "
            "give a PLY file or use the .pcd suffix for PCD"
        )
    if marker < 0:
        last_line = raw.count(b"\n") + 1
        raise InputError(
            f"{path}: the header has no end_header line (header line {last_line}); end the header with 'end_header'"
        )
    newline = raw.find(b"\n", marker)
    body = len(raw) if newline < 0 else newline + 1
    lines = raw[:marker].decode("latin-1").splitlines()
    fmt = None
    elements: list[_PlyElement] = []
    for number, line in enumerate(lines[1:], start=2):
        words = line.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        if words[0] == "format":
            if len(words) < 2 or words[1] not in _PLY_FORMATS:
                raise InputError(
                    f"{path}: unknown PLY format {' '.join(words[1:2])!r} (header line {number}); "
                    "use ascii, binary_little_endian or binary_big_endian"
                )
            fmt = words[1]
        elif words[0] == "element":
            if len(words) != 3 or not words[2].isdigit():
                raise InputError(
                    f"{path}: bad element line {line.strip()[:60]!r} (header line {number}); write 'element NAME COUNT'"
                )
            elements.append(_PlyElement(words[1], int(words[2]), number, []))
        elif words[0] == "property":
            if not elements:
                raise InputError(
                    f"{path}: a property before any element (header line {number}); put 'element NAME COUNT' first"
                )
            if len(words) == 5 and words[1] == "list" and words[2] in _PLY_TYPES and words[3] in _PLY_TYPES:
                elements[-1].properties.append((words[4], _PLY_TYPES[words[3]], _PLY_TYPES[words[2]]))
            elif len(words) == 3 and words[1] in _PLY_TYPES:
                elements[-1].properties.append((words[2], _PLY_TYPES[words[1]], None))
            else:
                raise InputError(
                    f"{path}: bad property line {line.strip()[:60]!r} (header line {number}); "
                    f"write 'property TYPE NAME' with TYPE one of {', '.join(sorted(_PLY_TYPES))}"
                )
        else:
            raise InputError(
                f"{path}: unknown header line {line.strip()[:60]!r} (header line {number}); "
                "a PLY header holds format, comment, obj_info, element and property lines"
            )
    if fmt is None:
        raise InputError(
            f"{path}: the header has no format line (header line 2); "
            "add 'format binary_little_endian 1.0' or 'format ascii 1.0'"
        )
    return fmt, elements, body, len(lines) + 1


def _ply_record(element: _PlyElement, order: str) -> np.dtype:
    return np.dtype([(name, order + kind) for name, kind, _ in element.properties])


def read_ply(path: str | Path, frame: str = "camera") -> PointCloud:
    """Read the vertices of a PLY file (ascii, binary little or big endian) as a point cloud.

    Positions come from the vertex element's x, y, z (float or double), normals from nx, ny, nz when
    present; faces and other elements are ignored, except PCL's ``camera`` element, whose
    view_px/view_py/view_pz rows are the viewpoints. Non-finite points are dropped.

    Args:
        path: the file.
        frame: the name of the frame the file's points are in.

    Raises:
        InputError: naming the file, the header line or vertex, and the fix, when the file is broken.
    """
    path = Path(path)
    raw = _read_bytes(path)
    fmt, elements, body, header_lines = _parse_ply_header(path, raw)
    vertex = next((e for e in elements if e.name == "vertex"), None)
    if vertex is None:
        raise InputError(
            f"{path}: the header has no vertex element (header line {header_lines}); "
            "add 'element vertex N' with x, y, z properties"
        )
    names = {name for name, _, _ in vertex.properties}
    for axis in ("x", "y", "z"):
        if axis not in names:
            raise InputError(
                f"{path}: the vertex element has no {axis!r} property (header line {vertex.line}); "
                "give the vertices x, y and z"
            )
    if not vertex.is_fixed():
        raise InputError(
            f"{path}: the vertex element has a list property (header line {vertex.line}); "
            "give the vertices scalar properties only"
        )
    wanted = {"vertex", "camera"}
    tables = (
        _ply_ascii(path, raw, elements, body, header_lines, wanted)
        if fmt == "ascii"
        else _ply_binary(path, raw, elements, body, _PLY_FORMATS[fmt], wanted)
    )
    table = tables["vertex"]
    xyz = np.column_stack([table["x"], table["y"], table["z"]]).astype(float)
    normals = (
        np.column_stack([table[n] for n in _PLY_NORMALS]).astype(float)
        if all(n in names for n in _PLY_NORMALS)
        else None
    )
    viewpoints = np.zeros((1, 3))
    camera = tables.get("camera")
    if camera is not None and len(camera) and all(n in (camera.dtype.names or ()) for n in _PLY_VIEWPOINT):
        viewpoints = np.column_stack([camera[n] for n in _PLY_VIEWPOINT]).astype(float)
    view_index = table["view"].astype(np.int64) if len(viewpoints) > 1 and "view" in names else None
    if view_index is None:
        viewpoints = viewpoints[:1]
    return _assemble(path, xyz, normals, viewpoints, view_index, frame)


def _ply_ascii(
    path: Path, raw: bytes, elements: list[_PlyElement], body: int, header_lines: int, wanted: set[str]
) -> dict[str, np.ndarray]:
    lines = raw[body:].decode("latin-1").splitlines()
    tables: dict[str, np.ndarray] = {}
    start = 0
    for element in elements:
        rows = lines[start : start + element.count]
        if element.name in wanted and element.is_fixed():
            width = len(element.properties)
            tokens = " ".join(rows).split()
            try:
                values = np.array(tokens, dtype=float)
            except ValueError:
                values = None
            if values is None or len(rows) != element.count or len(values) != width * element.count:
                _explain_ply_ascii(path, rows, element, header_lines + 1 + start)
            assert values is not None
            record = _ply_record(element, "<")
            table = np.empty(element.count, dtype=record)
            flat = values.reshape(element.count, width)
            for column, (name, _, _) in enumerate(element.properties):
                table[name] = flat[:, column]
            tables[element.name] = table
        start += element.count
    return tables


def _explain_ply_ascii(path: Path, rows: list[str], element: _PlyElement, first_line: int) -> None:
    width = len(element.properties)
    for index, row in enumerate(rows):
        tokens = row.split()
        if len(tokens) != width:
            raise InputError(
                f"{path}: {len(tokens)} values where the {element.name} properties need {width} "
                f"({element.name} {index}, file line {first_line + index}); "
                "write one value per property on each line"
            )
        for token in tokens:
            try:
                float(token)
            except ValueError:
                raise InputError(
                    f"{path}: {token[:30]!r} is not a number ({element.name} {index}, file line "
                    f"{first_line + index}); write plain decimal numbers"
                ) from None
    raise InputError(
        f"{path}: the data is truncated: {len(rows)} of {element.count} {element.name} rows "
        f"({element.name} {len(rows)}); write the missing rows or fix the element count"
    )


def _ply_binary(
    path: Path, raw: bytes, elements: list[_PlyElement], body: int, order: str, wanted: set[str]
) -> dict[str, np.ndarray]:
    tables: dict[str, np.ndarray] = {}
    offset = body
    for element in elements:
        if not wanted - set(tables):
            break
        if element.is_fixed():
            record = _ply_record(element, order)
            available = len(raw) - offset
            if available < record.itemsize * element.count:
                raise InputError(
                    f"{path}: the binary data is truncated: {element.count} {element.name} rows of "
                    f"{record.itemsize} bytes do not fit in {max(available, 0)} bytes ({element.name} "
                    f"{max(available, 0) // max(record.itemsize, 1)}); write the whole file"
                )
            if element.name in wanted:
                tables[element.name] = np.frombuffer(raw, dtype=record, count=element.count, offset=offset)
            offset += record.itemsize * element.count
            continue
        if "vertex" in tables:
            break  # a list element (faces) after the vertices: nothing more we need is cheaply reachable
        offset = _skip_ply_lists(path, raw, element, offset, order)
    return tables


def _skip_ply_lists(path: Path, raw: bytes, element: _PlyElement, offset: int, order: str) -> int:
    """Walk past an element with list properties that comes before the vertices (rare, so a loop)."""
    for row in range(element.count):
        for _, kind, count_kind in element.properties:
            if count_kind is None:
                offset += np.dtype(kind).itemsize
                continue
            count_type = np.dtype(order + count_kind)
            if offset + count_type.itemsize > len(raw):
                raise InputError(f"{path}: the binary data is truncated ({element.name} {row}); write the whole file")
            count = int(np.frombuffer(raw, dtype=count_type, count=1, offset=offset)[0])
            offset += count_type.itemsize + count * np.dtype(kind).itemsize
    return offset


def write_ply(path: str | Path, cloud: PointCloud, binary: bool = True) -> None:
    """Write a cloud as a PLY file: vertices x y z (nx ny nz when it has normals), and a camera element.

    Args:
        path: the file; replaced atomically.
        cloud: the cloud.
        binary: binary little endian when true, else ascii.
    """
    columns: list[tuple[str, np.ndarray, str]] = [(axis, cloud.points[:, i], "float") for i, axis in enumerate("xyz")]
    if cloud.normals is not None:
        columns += [(name, cloud.normals[:, i], "float") for i, name in enumerate(_PLY_NORMALS)]
    if len(cloud.viewpoints) > 1:
        assert cloud.view_index is not None
        columns.append(("view", cloud.view_index, "uint"))
    n = len(cloud)
    lines = [
        "ply",
        f"format {'binary_little_endian' if binary else 'ascii'} 1.0",
        "comment written by autotrans",
        f"element vertex {n}",
        *(f"property {kind} {name}" for name, _, kind in columns),
        f"element camera {len(cloud.viewpoints)}",
        *(f"property float {name}" for name in _PLY_VIEWPOINT),
        "end_header",
    ]
    head = ("\n".join(lines) + "\n").encode("ascii")
    record = np.dtype([(name, "<" + _PLY_TYPES[kind]) for name, _, kind in columns])
    table = np.empty(n, dtype=record)
    for name, values, _ in columns:
        table[name] = values
    cameras = cloud.viewpoints.astype("<f4")
    if binary:
        body = table.tobytes() + cameras.tobytes()
    else:
        rows = [" ".join(f"{v:.9g}" for v in row) for row in table.tolist()]
        rows += [" ".join(f"{v:.9g}" for v in row) for row in cameras.tolist()]
        body = ("\n".join(rows) + "\n").encode("ascii") if rows else b""
    write_atomic(path, head + body)
