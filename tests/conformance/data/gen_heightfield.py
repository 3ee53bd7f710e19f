#!/usr/bin/env python3
"""Writes data/hills.hf: a 17x17 Rayshade height field (little-endian int size,
then size*size float heights, row by row)."""
import math
import os
import struct

n = 17
with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "hills.hf"), "wb") as f:
    f.write(struct.pack("<i", n))
    for y in range(n):
        for x in range(n):
            f.write(struct.pack("<f", 0.25 + 0.2 * math.sin(x * 0.6) * math.cos(y * 0.45)))
