#!/usr/bin/env python3
"""Writes scenes/textures/mosaic_offset.png: a 128x128 mosaic of 4x4-texel squares whose
grid starts at texel (1, 2), as a sprite cropped out of an atlas at an odd offset would.
TC1 blocks aligned to texel 0 each straddle four squares; with eq. 8's grid offsets
d_u = 1, d_v = 2 every block holds one square (scenes/offset_tc1.json, docs section 13.8).
Deterministic: the colours come from a fixed integer hash. Standard library only."""
import struct
import zlib
from pathlib import Path

W = H = 128
OX, OY = 1, 2


def colour(cx, cy):
    h = (cx * 73856093) ^ (cy * 19349663) ^ 0x5BD1E995
    h = (h * 2654435761) & 0xFFFFFFFF
    return (h & 0xFF, (h >> 8) & 0xFF, (h >> 16) & 0xFF)


def main():
    rows = []
    for y in range(H):
        row = bytearray([0])  # filter: none
        for x in range(W):
            r, g, b = colour((x - OX) // 4, (y - OY) // 4)
            row += bytes([r, g, b, 255])
        rows.append(bytes(row))
    raw = b"".join(rows)

    def chunk(kind, data):
        c = struct.pack(">I", len(data)) + kind + data
        return c + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    png = b"\x89PNG\r\n\x1a\n"
    png += chunk(b"IHDR", struct.pack(">IIBBBBB", W, H, 8, 6, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw, 9))
    png += chunk(b"IEND", b"")
    out = Path(__file__).resolve().parent.parent / "scenes" / "textures" / "mosaic_offset.png"
    out.write_bytes(png)
    print(out)


if __name__ == "__main__":
    main()
