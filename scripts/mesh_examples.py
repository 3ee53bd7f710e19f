#!/usr/bin/env python3
"""Writes the small mesh files of examples/meshes/ (run from anywhere):

    python3 scripts/mesh_examples.py

- icosphere.obj (+ icosphere.mtl): an icosahedron subdivided 3 times onto the
  unit sphere (1280 triangles), with vertex normals, (u, v) and a material;
- terrain.ply: a 32x32-cell height field as binary little-endian PLY (2048
  triangles), y up, with per-vertex normals and colours.

examples/mesh.ray renders both with the `mesh` statement; `stochray render
examples/meshes/icosphere.obj` frames one alone."""
import math
import os
import struct

HERE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "examples", "meshes")


def icosphere(levels):
    t = (1 + math.sqrt(5)) / 2
    points = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t),
              (0, -1, -t), (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    points = [normalise(p) for p in points]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
             (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
             (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    for _ in range(levels):
        middle = {}

        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in middle:
                pa, pb = points[a], points[b]
                points.append(normalise(tuple((x + y) / 2 for x, y in zip(pa, pb))))
                middle[key] = len(points) - 1
            return middle[key]

        new = []
        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            new += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = new
    return points, faces


def normalise(p):
    n = math.sqrt(sum(x * x for x in p))
    return tuple(x / n for x in p)


def write_icosphere():
    points, faces = icosphere(3)
    with open(os.path.join(HERE, "icosphere.mtl"), "w") as f:
        f.write("# written by scripts/mesh_examples.py\n")
        f.write("newmtl copper\nKd 0.6 0.3 0.15\nKs 0.5 0.4 0.3\nNs 40\nd 1\nillum 2\n")
    with open(os.path.join(HERE, "icosphere.obj"), "w") as f:
        f.write("# icosphere, 3 subdivisions: written by scripts/mesh_examples.py\n")
        f.write("mtllib icosphere.mtl\no icosphere\n")
        for x, y, z in points:
            f.write("v %.6f %.6f %.6f\n" % (x, y, z))
        for x, y, z in points:
            f.write("vn %.6f %.6f %.6f\n" % (x, y, z))
        for x, y, z in points:
            u = 0.5 + math.atan2(z, x) / (2 * math.pi)
            v = 0.5 + math.asin(max(-1, min(1, y))) / math.pi
            f.write("vt %.6f %.6f\n" % (u, v))
        f.write("usemtl copper\n")
        for a, b, c in faces:
            f.write("f %d/%d/%d %d/%d/%d %d/%d/%d\n" % ((a + 1,) * 3 + (b + 1,) * 3 + (c + 1,) * 3))


def write_terrain(cells=32):
    def height(x, z):
        return 0.15 * math.sin(5 * x) * math.cos(4 * z) + 0.05 * math.sin(13 * x + 7 * z)

    vertices = []
    for j in range(cells + 1):
        for i in range(cells + 1):
            x, z = 2.0 * i / cells - 1, 2.0 * j / cells - 1
            y = height(x, z)
            h = 1e-3
            dx = (height(x + h, z) - height(x - h, z)) / (2 * h)
            dz = (height(x, z + h) - height(x, z - h)) / (2 * h)
            n = normalise((-dx, 1.0, -dz))
            shade = (y + 0.2) / 0.4
            color = (int(60 + 120 * shade), int(110 + 80 * shade), int(50 + 40 * shade))
            vertices.append(((x, y, z), n, tuple(max(0, min(255, c)) for c in color)))
    faces = []
    for j in range(cells):
        for i in range(cells):
            a = j * (cells + 1) + i
            faces.append((a, a + cells + 1, a + 1))
            faces.append((a + 1, a + cells + 1, a + cells + 2))
    header = ("ply\nformat binary_little_endian 1.0\ncomment written by scripts/mesh_examples.py\n"
              "element vertex %d\nproperty float x\nproperty float y\nproperty float z\n"
              "property float nx\nproperty float ny\nproperty float nz\n"
              "property uchar red\nproperty uchar green\nproperty uchar blue\n"
              "element face %d\nproperty list uchar int vertex_indices\nend_header\n"
              % (len(vertices), len(faces)))
    with open(os.path.join(HERE, "terrain.ply"), "wb") as f:
        f.write(header.encode("ascii"))
        for p, n, c in vertices:
            f.write(struct.pack("<6f3B", *p, *n, *c))
        for face in faces:
            f.write(struct.pack("<B3i", 3, *face))


if __name__ == "__main__":
    os.makedirs(HERE, exist_ok=True)
    write_icosphere()
    write_terrain()
