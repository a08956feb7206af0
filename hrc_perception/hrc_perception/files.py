"""Offline inputs: PCD files (ascii / binary / binary_compressed) and depth + colour PNG pairs.

Our own PCD reader, because open3d's ``read_point_cloud`` returns a flat (N, 3) cloud without
WIDTH × HEIGHT (with ``remove_nan_points=False`` the order is kept, so the test compares against
it). The LZF decoder of ``binary_compressed`` is a numba kernel: 19 ms for the 2 MB five_people
file once compiled (open3d: 104 ms); the first call in a fresh cache compiles it (~2.4 s).
"""

from __future__ import annotations

from pathlib import Path

import numba
import numpy as np
from hrc_kinematics._numba_cache import flush_stale_caches
from numpy.typing import NDArray

from hrc_perception.cloud import CameraIntrinsics, Cloud, cloud_from_depth
from hrc_perception.errors import InvalidCloud, PcdFormatError

__all__ = ["read_pcd", "read_rgbd_pngs", "write_pcd"]

_TYPES = {("F", 4): np.float32, ("F", 8): np.float64, ("U", 1): np.uint8, ("U", 2): np.uint16}
_TYPES |= {("U", 4): np.uint32, ("I", 1): np.int8, ("I", 2): np.int16, ("I", 4): np.int32}


@numba.njit(cache=True)
def _lzf_decompress(src: NDArray[np.uint8], out_len: int) -> NDArray[np.uint8]:  # pragma: no cover
    """Decode an LZF stream (liblzf format, as PCL writes it); returns ``out_len`` bytes."""
    out = np.empty(out_len, dtype=np.uint8)
    ip = 0
    op = 0
    n = src.size
    while ip < n:
        ctrl = int(src[ip])
        ip += 1
        if ctrl < 32:  # literal run of ctrl + 1 bytes
            length = ctrl + 1
            if op + length > out_len or ip + length > n:
                return out[:0]
            out[op : op + length] = src[ip : ip + length]
            op += length
            ip += length
        else:  # back reference
            length = ctrl >> 5
            if length == 7:
                if ip >= n:
                    return out[:0]
                length += int(src[ip])
                ip += 1
            if ip >= n:
                return out[:0]
            ref = op - ((ctrl & 0x1F) << 8) - int(src[ip]) - 1
            ip += 1
            length += 2
            if ref < 0 or op + length > out_len:
                return out[:0]
            for k in range(length):  # may overlap: byte by byte
                out[op + k] = out[ref + k]
            op += length
    if op != out_len:
        return out[:0]
    return out


def _parse_header(path: Path, raw: bytes) -> tuple[dict[str, list[str]], int]:
    header: dict[str, list[str]] = {}
    pos = 0
    while True:
        end = raw.find(b"\n", pos)
        if end < 0:
            raise PcdFormatError(path, "header has no DATA line")
        line = raw[pos:end].decode("ascii", errors="replace").strip()
        pos = end + 1
        if not line or line.startswith("#"):
            continue
        key, *vals = line.split()
        header[key.upper()] = vals
        if key.upper() == "DATA":
            return header, pos


def _unpack_rgb(packed: NDArray[np.generic]) -> NDArray[np.uint8]:
    """PCL packs rgb(a) in one 32-bit word 0xAARRGGBB (stored as float or uint)."""
    u = np.ascontiguousarray(packed).view(np.uint32)
    return np.stack([(u >> 16) & 255, (u >> 8) & 255, u & 255], axis=-1).astype(np.uint8)


def read_pcd(path: str | Path, *, frame: str = "camera_color_optical_frame") -> Cloud:
    """Read a PCD v0.7 file into a :class:`Cloud`, organized when HEIGHT > 1.

    Supports fields ``x y z`` plus optional ``rgb``/``rgba`` (packed 32-bit), any extra
    fields are skipped; DATA ``ascii``, ``binary`` and ``binary_compressed`` (LZF).

    Raises:
        PcdFormatError: the file is missing, truncated, or has an unsupported layout.
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise PcdFormatError(path, f"cannot read: {exc.strerror}") from None
    header, pos = _parse_header(path, raw)
    try:
        fields = header["FIELDS"]
        sizes = [int(s) for s in header["SIZE"]]
        types = header["TYPE"]
        counts = [int(c) for c in header.get("COUNT", ["1"] * len(fields))]
        width = int(header["WIDTH"][0])
        height = int(header.get("HEIGHT", ["1"])[0])
        n = int(header.get("POINTS", [str(width * height)])[0])
        data_kind = header["DATA"][0].lower()
    except (KeyError, ValueError, IndexError) as exc:
        raise PcdFormatError(path, f"bad or missing header field: {exc}") from None
    if not (len(fields) == len(sizes) == len(types) == len(counts)):
        raise PcdFormatError(path, "FIELDS, SIZE, TYPE and COUNT differ in length")
    if n != width * height:
        raise PcdFormatError(path, f"POINTS {n} != WIDTH {width} × HEIGHT {height}")
    if not {"x", "y", "z"} <= set(fields):
        raise PcdFormatError(path, f"needs fields x y z, has {fields}")
    if len(set(fields)) != len(fields):
        raise PcdFormatError(path, f"FIELDS repeats a name: {fields}")
    if width < 1 or height < 1:
        raise PcdFormatError(path, f"WIDTH {width} and HEIGHT {height} must be >= 1")
    for f, c in zip(fields, counts, strict=True):
        if c < 1 or (c != 1 and f in ("x", "y", "z", "rgb", "rgba")):
            raise PcdFormatError(path, f"field {f!r}: COUNT {c} (x y z rgb need COUNT 1)")
    dtypes = []
    for f, s, t, c in zip(fields, sizes, types, counts, strict=True):
        dt = _TYPES.get((t.upper(), s))
        if dt is None:
            raise PcdFormatError(path, f"field {f!r}: unsupported TYPE {t} SIZE {s}")
        dtypes.append((f, dt, c))
    cols: dict[str, NDArray[np.generic]] = {}
    body = raw[pos:]
    if data_kind == "ascii":
        try:
            table = np.loadtxt(body.decode("ascii").splitlines(), dtype=np.float64, ndmin=2)
        except ValueError as exc:
            raise PcdFormatError(path, f"bad ascii data: {exc}") from None
        if table.shape != (n, sum(counts)):
            raise PcdFormatError(
                path, f"ascii data is {table.shape}, expected ({n}, {sum(counts)})"
            )
        col = 0
        for f, dt, c in dtypes:
            vals = table[:, col]
            if f in ("rgb", "rgba"):  # ascii rgb is the packed word printed as a float or int
                vals = (
                    vals.astype(np.float32) if np.dtype(dt).kind == "f" else vals.astype(np.uint32)
                )
            cols[f] = vals
            col += c
    elif data_kind == "binary":
        rec = np.dtype([(f, dt, (c,)) if c > 1 else (f, dt) for f, dt, c in dtypes])
        if len(body) < rec.itemsize * n:
            raise PcdFormatError(
                path, f"binary data truncated: {len(body)} < {rec.itemsize * n} bytes"
            )
        arr = np.frombuffer(body, dtype=rec, count=n)
        cols = {f: arr[f] for f, _, _ in dtypes}
    elif data_kind == "binary_compressed":
        if len(body) < 8:
            raise PcdFormatError(path, "binary_compressed data has no size words")
        csize, usize = (int(v) for v in np.frombuffer(body[:8], dtype="<u4"))
        expected = sum(np.dtype(dt).itemsize * c for _, dt, c in dtypes) * n
        if usize != expected or len(body) < 8 + csize:
            raise PcdFormatError(path, f"compressed sizes {csize}/{usize} do not match the header")
        out = _lzf_decompress(np.frombuffer(body[8 : 8 + csize], dtype=np.uint8), usize)
        if out.size != usize:
            raise PcdFormatError(path, "corrupt LZF data")
        off = 0  # column-major: all x, then all y, ...
        for f, dt, c in dtypes:
            nbytes = np.dtype(dt).itemsize * c * n
            cols[f] = out[off : off + nbytes].view(dt)
            off += nbytes
    else:
        raise PcdFormatError(path, f"unsupported DATA {data_kind!r}")
    xyz = np.stack([cols["x"], cols["y"], cols["z"]], axis=-1).astype(np.float32)
    rgb = None
    for key in ("rgb", "rgba"):
        if key in cols:
            rgb = _unpack_rgb(cols[key].astype(cols[key].dtype, copy=False))
            break
    if height > 1:
        xyz = xyz.reshape(height, width, 3)
        rgb = None if rgb is None else rgb.reshape(height, width, 3)
    else:
        keep = np.isfinite(xyz).all(axis=1)
        xyz = xyz[keep]
        rgb = None if rgb is None else rgb[keep]
    return Cloud(xyz, rgb, frame=frame)


def write_pcd(path: str | Path, cloud: Cloud, *, data: str = "binary") -> None:
    """Write a cloud as PCD v0.7 (``x y z`` + packed ``rgba`` when coloured), ascii or binary."""
    if data not in ("ascii", "binary"):
        raise PcdFormatError(path, f"write supports DATA ascii or binary, not {data!r}")
    xyz = cloud.xyz
    height, width = (xyz.shape[0], xyz.shape[1]) if cloud.organized else (1, xyz.shape[0])
    flat = xyz.reshape(-1, 3)
    fields = [("x", "<f4"), ("y", "<f4"), ("z", "<f4")]
    if cloud.rgb is not None:
        fields.append(("rgba", "<u4"))
    rec = np.zeros(flat.shape[0], dtype=fields)
    rec["x"], rec["y"], rec["z"] = flat[:, 0], flat[:, 1], flat[:, 2]
    if cloud.rgb is not None:
        c = cloud.rgb.reshape(-1, 3).astype(np.uint32)
        rec["rgba"] = (255 << 24) | (c[:, 0] << 16) | (c[:, 1] << 8) | c[:, 2]
    names = " ".join(f for f, _ in fields)
    k = len(fields)
    head = (
        "# .PCD v0.7 - Point Cloud Data file format (written by hrc_perception)\n"
        f"VERSION 0.7\nFIELDS {names}\nSIZE {' '.join(['4'] * k)}\n"
        f"TYPE {'F F F' + (' U' if k == 4 else '')}\nCOUNT {' '.join(['1'] * k)}\n"
        f"WIDTH {width}\nHEIGHT {height}\nVIEWPOINT 0 0 0 1 0 0 0\n"
        f"POINTS {flat.shape[0]}\nDATA {data}\n"
    )
    with Path(path).open("wb") as fh:
        fh.write(head.encode("ascii"))
        if data == "binary":
            fh.write(rec.tobytes())
        else:
            for row in rec:
                vals = [f"{row[f]:.6g}" for f in ("x", "y", "z")]
                if k == 4:
                    vals.append(str(int(row["rgba"])))
                fh.write((" ".join(vals) + "\n").encode("ascii"))


def read_rgbd_pngs(
    depth_path: str | Path,
    rgb_path: str | Path | None,
    intrinsics: CameraIntrinsics,
    *,
    frame: str = "camera_color_optical_frame",
) -> Cloud:
    """Read a 16-bit depth PNG (+ optional aligned colour PNG) into an organized cloud."""
    from PIL import Image, UnidentifiedImageError

    def _load(p: str | Path, colour: bool) -> NDArray[np.generic]:
        try:
            with Image.open(p) as im:
                return np.asarray(im.convert("RGB") if colour else im)
        except (OSError, UnidentifiedImageError) as exc:
            raise InvalidCloud(f"{p}: cannot read image: {exc}") from None

    depth = _load(depth_path, colour=False)
    if depth.ndim != 2 or depth.dtype.kind not in "ui":
        raise InvalidCloud(
            f"{depth_path}: depth PNG must be single-channel integer, got {depth.dtype} {depth.shape}"
        )
    rgb = None if rgb_path is None else _load(rgb_path, colour=True)
    return cloud_from_depth(depth, intrinsics, rgb, frame=frame)


flush_stale_caches(__name__)  # numba checks only this file (hrc_kinematics._numba_cache)
