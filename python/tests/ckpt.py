"""An independent reader of the CLI's checkpoint format (documented in
host/src/uq/checkpoint.rs), used to check what a run recorded: version 2
(CRC-32, the current writer) and version 1 (FNV-1a 64, older files)."""

import struct
import zlib

# magic line, record magic, checksum size and function, per version
FORMATS = [
    (b"DUALRUB-CHECKPOINT 2\n", 0x32535244, 4, lambda d: zlib.crc32(d) & 0xFFFFFFFF),
    (b"DUALRUB-CHECKPOINT 1\n", 0x31535244, 8, None),
]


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
    for magic_line, record, sum_len, crc in FORMATS:
        if b.startswith(magic_line):
            break
    else:
        return []
    checksum = crc if crc is not None else fnv
    sum_fmt = "<I" if sum_len == 4 else "<Q"
    p = len(magic_line)
    if len(b) < p + 4:
        return []
    (n,) = struct.unpack_from("<I", b, p)
    p += 4 + n + sum_len
    out = []
    while p + 16 <= len(b):
        magic, index, count = struct.unpack_from("<IQI", b, p)
        end = p + 16 + 8 * count
        if magic != record or end + sum_len > len(b):
            break
        (s,) = struct.unpack_from(sum_fmt, b, end)
        if checksum(b[p + 4 : end]) != s:
            break
        out.append(index)
        p = end + sum_len
    return out
