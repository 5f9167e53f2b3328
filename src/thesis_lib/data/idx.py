"""The IDX file format, in which MNIST and Fashion-MNIST are distributed.

An IDX file is a tiny header followed by one dense array. The header is a 4-byte magic
number, two zero bytes, then a byte naming the element type and a byte giving the number of
dimensions, followed by each dimension as a big-endian 32-bit integer. The data follow in
C order, big-endian. Files are often gzip-compressed (``*.gz``); the reader recognises
compression by the gzip signature rather than by the file name, and it checks that the
payload is exactly as long as the header promises, so a truncated download is caught here.
"""

from __future__ import annotations

import gzip
from pathlib import Path

import numpy as np

from thesis_lib.data._common import sha256_bytes

#: IDX type byte -> big-endian numpy dtype.
DTYPES: dict[int, np.dtype] = {
    0x08: np.dtype(">u1"),
    0x09: np.dtype(">i1"),
    0x0B: np.dtype(">i2"),
    0x0C: np.dtype(">i4"),
    0x0D: np.dtype(">f4"),
    0x0E: np.dtype(">f8"),
}
_CODES = {dt.newbyteorder("="): code for code, dt in DTYPES.items()}
_GZIP_SIGNATURE = b"\x1f\x8b"


class IDXError(ValueError):
    """A file that is not valid IDX (bad magic number, unknown type, wrong length)."""


def read_bytes(path: str | Path) -> bytes:
    """The file's IDX bytes, decompressed when the file is gzip."""
    raw = Path(path).read_bytes()
    if raw[:2] == _GZIP_SIGNATURE:
        try:
            return gzip.decompress(raw)
        except (OSError, EOFError) as e:
            raise IDXError(f"{path}: corrupt gzip stream ({e})") from None
    return raw


def content_sha256(path: str | Path) -> str:
    """sha256 of the decompressed IDX bytes: the same for a file and its ``.gz``."""
    return sha256_bytes(read_bytes(path))


def parse(buf: bytes, name: str = "<bytes>", expected_ndim: int | None = None) -> np.ndarray:
    """Decode IDX bytes into a native-endian numpy array (a copy, writable)."""
    if len(buf) < 4:
        raise IDXError(f"{name}: {len(buf)} bytes is too short for an IDX header")
    zero0, zero1, code, ndim = buf[:4]
    if zero0 or zero1:
        raise IDXError(f"{name}: bad magic number 0x{buf[:4].hex()} "
                       "(an IDX file starts with two zero bytes)")
    if code not in DTYPES:
        raise IDXError(f"{name}: unknown IDX element type 0x{code:02x} in magic number "
                       f"0x{buf[:4].hex()} (known: {', '.join(f'0x{c:02x}' for c in DTYPES)})")
    if ndim == 0:
        raise IDXError(f"{name}: magic number 0x{buf[:4].hex()} declares zero dimensions")
    if expected_ndim is not None and ndim != expected_ndim:
        raise IDXError(f"{name}: expected {expected_ndim} dimensions, the header says {ndim}")
    header = 4 + 4 * ndim
    if len(buf) < header:
        raise IDXError(f"{name}: header needs {header} bytes, file has {len(buf)}")
    shape = tuple(int(d) for d in np.frombuffer(buf, dtype=">u4", count=ndim, offset=4))
    dtype = DTYPES[code]
    expected = int(np.prod(shape, dtype=np.int64)) * dtype.itemsize
    if len(buf) - header != expected:
        raise IDXError(f"{name}: shape {shape} of {dtype.name} needs {expected} data bytes, "
                       f"found {len(buf) - header} (truncated or not this format)")
    data = np.frombuffer(buf, dtype=dtype, offset=header).reshape(shape)
    return data.astype(dtype.newbyteorder("="))


def read_idx(path: str | Path, expected_ndim: int | None = None) -> np.ndarray:
    """Read an IDX file (raw or gzip) into a numpy array of its native type."""
    path = Path(path)
    return parse(read_bytes(path), name=str(path), expected_ndim=expected_ndim)


def write_idx(path: str | Path, array: np.ndarray, compress: bool | None = None) -> Path:
    """Write ``array`` as IDX; gzip when ``compress`` (default: when the name ends .gz)."""
    path = Path(path)
    a = np.asarray(array)
    key = a.dtype.newbyteorder("=")
    if key not in _CODES:
        raise IDXError(f"IDX has no element type for {a.dtype} "
                       "(uint8, int8, int16, int32, float32, float64)")
    if a.ndim == 0 or a.ndim > 255:
        raise IDXError(f"IDX needs 1 to 255 dimensions, got {a.ndim}")
    header = bytes([0, 0, _CODES[key], a.ndim]) + np.asarray(a.shape, dtype=">u4").tobytes()
    buf = header + np.ascontiguousarray(a, dtype=DTYPES[_CODES[key]]).tobytes()
    if compress if compress is not None else path.suffix == ".gz":
        buf = gzip.compress(buf, mtime=0)
    path.write_bytes(buf)
    return path
