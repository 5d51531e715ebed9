"""The HDF5 superblock's file-consistency flags, read and cleared.

A file opened for writing with the version-3 superblock (which SWMR needs) is marked
"open for write" in its superblock until it is closed.  A writer killed with SIGKILL, or
by the machine going down, leaves the mark behind, and the HDF5 library then refuses to
open the file for writing (and, without SWMR, for reading).  The HDF5 tools clear it with
``h5clear -s``; :func:`clear_status_flags` does the same in Python, for files whose writer
is known to be gone (the caller holds the file's :class:`~interfacelab.io.lock.OutputLock`).

The layout (HDF5 file format specification, superblock versions 2 and 3): signature (8
bytes), version, size of offsets, size of lengths, consistency flags (1 byte each), four
addresses (base, superblock extension, end of file, root object header), and a Jenkins
lookup3 checksum of all preceding bytes.
"""

from __future__ import annotations

import os
import struct
from pathlib import Path

SIGNATURE = b"\x89HDF\r\n\x1a\n"
_MASK = 0xFFFFFFFF


def _rot(x: int, k: int) -> int:
    return ((x << k) | (x >> (32 - k))) & _MASK


def _mix(a: int, b: int, c: int) -> tuple[int, int, int]:
    a = (a - c) & _MASK
    a ^= _rot(c, 4)
    c = (c + b) & _MASK
    b = (b - a) & _MASK
    b ^= _rot(a, 6)
    a = (a + c) & _MASK
    c = (c - b) & _MASK
    c ^= _rot(b, 8)
    b = (b + a) & _MASK
    a = (a - c) & _MASK
    a ^= _rot(c, 16)
    c = (c + b) & _MASK
    b = (b - a) & _MASK
    b ^= _rot(a, 19)
    a = (a + c) & _MASK
    c = (c - b) & _MASK
    c ^= _rot(b, 4)
    b = (b + a) & _MASK
    return a, b, c


def _final(a: int, b: int, c: int) -> int:
    c ^= b
    c = (c - _rot(b, 14)) & _MASK
    a ^= c
    a = (a - _rot(c, 11)) & _MASK
    b ^= a
    b = (b - _rot(a, 25)) & _MASK
    c ^= b
    c = (c - _rot(b, 16)) & _MASK
    a ^= c
    a = (a - _rot(c, 4)) & _MASK
    b ^= a
    b = (b - _rot(a, 14)) & _MASK
    c ^= b
    c = (c - _rot(b, 24)) & _MASK
    return c


def lookup3(data: bytes, initval: int = 0) -> int:
    """Bob Jenkins' lookup3 ``hashlittle`` of ``data``, the checksum HDF5 metadata carries."""
    n = len(data)
    a = b = c = (0xDEADBEEF + n + initval) & _MASK
    i = 0
    while n - i > 12:
        x, y, z = struct.unpack_from("<III", data, i)
        a, b, c = _mix((a + x) & _MASK, (b + y) & _MASK, (c + z) & _MASK)
        i += 12
    rest = n - i
    if rest == 0:
        return c
    tail = data[i:] + bytes(12 - rest)
    a = (a + struct.unpack_from("<I", tail, 0)[0]) & _MASK
    b = (b + struct.unpack_from("<I", tail, 4)[0]) & _MASK
    c = (c + struct.unpack_from("<I", tail, 8)[0]) & _MASK
    return _final(a, b, c)


def _locate(fh) -> int | None:
    """Offset of the superblock (0, 512, 1024, ...), or None if there is none."""
    size = os.fstat(fh.fileno()).st_size
    offset = 0
    while offset + 8 <= size:
        fh.seek(offset)
        if fh.read(8) == SIGNATURE:
            return offset
        offset = 512 if offset == 0 else offset * 2
    return None


def _read(fh, offset: int) -> tuple[bytes, int] | None:
    """The version-2/3 superblock at ``offset`` (without checksum) and its version."""
    fh.seek(offset)
    head = fh.read(12)
    if len(head) < 12 or head[8] not in (2, 3):
        return None
    size_offsets = head[9]
    body = head + fh.read(4 * size_offsets)
    fh.seek(offset + len(body))
    stored = fh.read(4)
    if len(stored) < 4 or struct.unpack("<I", stored)[0] != lookup3(body):
        return None
    return body, head[8]


def status_flags(path) -> int:
    """The consistency flags of ``path``'s superblock (0 for a cleanly closed file or an
    old-format superblock without flags)."""
    with open(path, "rb") as fh:
        offset = _locate(fh)
        found = _read(fh, offset) if offset is not None else None
    return 0 if found is None else found[0][11]


def clear_status_flags(path) -> bool:
    """Clear the "open for write" marks of ``path``'s superblock; return whether any were set.

    A writer stopped by a full disk may also leave the file shorter than the end of file
    its superblock records (its last write failed); the file is then extended with zeros
    to that length, which is what HDF5 needs to open it again (``h5clear --increment``
    does the same).  Only call this when no process has the file open for writing.
    """
    p = Path(path)
    with open(p, "r+b") as fh:
        offset = _locate(fh)
        found = _read(fh, offset) if offset is not None else None
        if found is None:
            return False
        body = bytearray(found[0])
        size_offsets = body[9]
        eof_at = 12 + 2 * size_offsets
        stored_eof = int.from_bytes(body[eof_at : eof_at + size_offsets], "little")
        base = int.from_bytes(body[12 : 12 + size_offsets], "little")
        if os.fstat(fh.fileno()).st_size < base + stored_eof:
            fh.truncate(base + stored_eof)
        if body[11] == 0:
            return False
        body[11] = 0
        fh.seek(offset)
        fh.write(bytes(body) + struct.pack("<I", lookup3(bytes(body))))
        fh.flush()
        os.fsync(fh.fileno())
    return True
