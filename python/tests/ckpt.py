"""An independent reader of the CLI's checkpoint format (documented in
host/src/uq/checkpoint.rs), used to check what a run recorded."""

import struct

MAGIC = b"DUALRUB-CHECKPOINT 1\n"
RECORD = 0x31535244


def fnv(data: bytes) -> int:
    h = 0xCBF29CE484222325
    for b in data:
        h ^= b
        h = (h * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


def record_indices(path):
    """Indices of the complete, checksummed records, in file order (a torn
    tail is ignored, as the reader in the library does)."""
    b = open(path, "rb").read()
    if not b.startswith(MAGIC):
        return []
    p = len(MAGIC)
    if len(b) < p + 4:
        return []
    (n,) = struct.unpack_from("<I", b, p)
    p += 4 + n + 8
    out = []
    while p + 16 <= len(b):
        magic, index, count = struct.unpack_from("<IQI", b, p)
        end = p + 16 + 8 * count
        if magic != RECORD or end + 8 > len(b):
            break
        (s,) = struct.unpack_from("<Q", b, end)
        if fnv(b[p + 4 : end]) != s:
            break
        out.append(index)
        p = end + 8
    return out
