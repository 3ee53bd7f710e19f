#!/usr/bin/env python3
"""Writes the conformance scenes' test images in Rayshade's raw image format
(a text line "W H", then W*H RGB bytes; the first row is v = 0)."""


def write(name, width, height, texel):
    with open(name, "wb") as out:
        out.write(b"%d %d\n" % (width, height))
        for y in range(height):
            for x in range(width):
                out.write(bytes(texel(x, y)))


# 8x8: red grows with the column, green with the row, blue alternates, so
# every texel is distinct and the orientation shows.
write("grid8.raw", 8, 8, lambda x, y: (32 * x + 16, 32 * y + 16, 230 if (x + y) % 2 else 40))
# 4x2: a coarse strip of colours for tiling and wrap-around.
colours = [(240, 40, 40), (40, 200, 40), (40, 60, 240), (240, 220, 40),
           (240, 240, 240), (30, 30, 30), (200, 40, 200), (40, 200, 200)]
write("strip4x2.raw", 4, 2, lambda x, y: colours[y * 4 + x])
