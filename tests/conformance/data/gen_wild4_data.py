"""Writes the data files of the wild4-* conformance scenes (round 4, "data and
textures"), in the forms real programs write them. Run in this folder:
python3 gen_wild4_data.py

- quad4.raw: a 4x4 Rayshade raw image whose header line carries a third word
  ("4 4 255"), as some converters write it; Rayshade reads only "W H".
- checks6x3.raw: a 6x3 raw image with a CRLF header line.
- wild4-semicolon.map: a 256-entry colour map, each line "R G B;  # entry N"
  with CRLF line ends.
- wild4-latin1.map: a 64-entry colour map with a Latin-1 comment on each line.
- wild4-holes.hf: a 17x17 height field (little-endian) with a NaN and an
  infinite height (each a small hole in Rayshade 4.0.6) and an unset one.
"""
import math
import struct


def raw(name, width, height, pixel, header):
    with open(name, "wb") as out:
        out.write(header.encode())
        for y in range(height):
            for x in range(width):
                out.write(bytes(pixel(x, y)))


colours = [(230, 40, 40), (40, 200, 60), (50, 70, 220), (240, 220, 50)]
raw("quad4.raw", 4, 4, lambda x, y: colours[(x + 2 * y) % 4], "4 4 255\n")
raw("checks6x3.raw", 6, 3,
    lambda x, y: ((x * 40) % 256, y * 120, 255 - x * 40), "6 3\r\n")

with open("wild4-semicolon.map", "wb") as out:
    for i in range(256):
        out.write(f"{i} {(i * 3) % 256} {255 - i};  # entry {i}\r\n".encode())

with open("wild4-latin1.map", "wb") as out:
    for i in range(64):
        line = f"{255 - 4 * i}\t{4 * i} 60   couleur \xe9t\xe9 {i}\n"
        out.write(line.encode("latin-1"))

with open("wild4-holes.hf", "wb") as out:
    n = 17
    out.write(struct.pack("<i", n))
    for i in range(n):
        for j in range(n):
            h = 0.12 * math.cos(5 * i / (n - 1)) + 0.08 * math.sin(7 * j / (n - 1))
            if (i, j) == (8, 8):
                h = float("nan")
            elif (i, j) == (3, 12):
                h = float("inf")
            elif (i, j) == (12, 4):
                h = -5000.0
            out.write(struct.pack("<f", h))
