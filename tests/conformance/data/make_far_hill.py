#!/usr/bin/env python3
"""Writes far-hill.hf, the height field of the far-* conformance scenes: Rayshade's
binary format (a little-endian 32-bit N, then N*N little-endian floats, row i at
y = i/(N-1)), N = 17, a smooth hill z = 0.8 exp(-8 r^2) plus a ripple.

usage: python3 make_far_hill.py   (from tests/conformance/data)"""
import math
import struct

N = 17
with open("far-hill.hf", "wb") as out:
    out.write(struct.pack("<i", N))
    for i in range(N):
        for j in range(N):
            x, y = j / (N - 1) - 0.5, i / (N - 1) - 0.5
            z = 0.8 * math.exp(-8 * (x * x + y * y)) + 0.1 * math.sin(6 * x) * math.cos(5 * y)
            out.write(struct.pack("<f", z))
