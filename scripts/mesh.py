#!/usr/bin/env python3
"""Writes a wavy triangulated surface with about N triangles, as a Rayshade
scene (default), a Wavefront OBJ or a binary little-endian PLY:

    python3 scripts/mesh.py 1000000 > mesh.ray
    python3 scripts/mesh.py 1000000 obj > mesh.obj
    python3 scripts/mesh.py 1000000 ply > mesh.ply

Used by BENCHMARKS.md for memory per million triangles and load speed. Every
vertex carries a normal (Phong triangles, the common case of converted
meshes). The OBJ and PLY hold the same vertices and triangles as the scene,
indexed (z up, as the scene; `stochray render mesh.obj` looks at it with y up)."""
import math
import struct
import sys

SCALE = 10.0


def main():
    target = int(sys.argv[1]) if len(sys.argv) > 1 else 100_000
    kind = sys.argv[2] if len(sys.argv) > 2 else "ray"
    cells = max(1, int(math.sqrt(target / 2)))

    def vertex(i, j):
        x, y = 2.0 * i / cells - 1.0, 2.0 * j / cells - 1.0
        z = 0.1 * math.sin(6 * x) * math.cos(6 * y)
        # Normal of z = f(x, y): (-df/dx, -df/dy, 1).
        dx = 0.6 * math.cos(6 * x) * math.cos(6 * y)
        dy = -0.6 * math.sin(6 * x) * math.sin(6 * y)
        # Ten units across, so that even 10M triangles stay above Rayshade's
        # size limit (|e0 x e1| >= 1e-5), which `.ray` triangles obey.
        return SCALE * x, SCALE * y, SCALE * z, -dx, -dy

    if kind == "ray":
        write_ray(cells, vertex)
    elif kind == "obj":
        write_obj(cells, vertex)
    elif kind == "ply":
        write_ply(cells, vertex)
    else:
        sys.exit("usage: mesh.py N [ray|obj|ply]")


def write_ray(cells, vertex):
    out = sys.stdout
    out.write("/* %d triangles, written by scripts/mesh.py */\n" % (2 * cells * cells))
    out.write("screen 512 512\nsamples 2\neyep 0 -22 16\nlookp 0 0 0\nup 0 0 1\nfov 40\n")
    out.write("light 1 directional 1 -1 2\nsurface s diffuse 0.8 0.7 0.5 specular 0.2 0.2 0.2 specpow 20\n")

    def point(i, j):
        return "%.5f %.5f %.5f  %.4f %.4f 1" % vertex(i, j)

    for i in range(cells):
        for j in range(cells):
            a, b, c, d = point(i, j), point(i + 1, j), point(i + 1, j + 1), point(i, j + 1)
            out.write("triangle s %s  %s  %s\n" % (a, b, c))
            out.write("triangle s %s  %s  %s\n" % (a, c, d))


def index(i, j, cells):
    return i * (cells + 1) + j


def faces(cells):
    for i in range(cells):
        for j in range(cells):
            a, b = index(i, j, cells), index(i + 1, j, cells)
            c, d = index(i + 1, j + 1, cells), index(i, j + 1, cells)
            yield a, b, c
            yield a, c, d


def write_obj(cells, vertex):
    out = sys.stdout
    out.write("# %d triangles, written by scripts/mesh.py\n" % (2 * cells * cells))
    points = [vertex(i, j) for i in range(cells + 1) for j in range(cells + 1)]
    for x, y, z, _, _ in points:
        out.write("v %.5f %.5f %.5f\n" % (x, y, z))
    for _, _, _, nx, ny in points:
        out.write("vn %.4f %.4f 1\n" % (nx, ny))
    for a, b, c in faces(cells):
        out.write("f %d//%d %d//%d %d//%d\n" % (a + 1, a + 1, b + 1, b + 1, c + 1, c + 1))


def write_ply(cells, vertex):
    out = sys.stdout.buffer
    n_vertices, n_faces = (cells + 1) ** 2, 2 * cells * cells
    out.write(("ply\nformat binary_little_endian 1.0\ncomment written by scripts/mesh.py\n"
               "element vertex %d\nproperty float x\nproperty float y\nproperty float z\n"
               "property float nx\nproperty float ny\nproperty float nz\n"
               "element face %d\nproperty list uchar int vertex_indices\nend_header\n"
               % (n_vertices, n_faces)).encode("ascii"))
    for i in range(cells + 1):
        for j in range(cells + 1):
            x, y, z, nx, ny = vertex(i, j)
            out.write(struct.pack("<6f", x, y, z, nx, ny, 1.0))
    for a, b, c in faces(cells):
        out.write(struct.pack("<B3i", 3, a, b, c))


if __name__ == "__main__":
    main()
