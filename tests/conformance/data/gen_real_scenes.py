#!/usr/bin/env python3
"""Writes the real-*.ray conformance scenes: files in the style of programs that
emit Rayshade for a parallel-looking view (issue 17, issue 11).

- real-lsystem-far.ray: an L-system plant modeller's output: nested named
  objects (leaf, twig, branch), about 1 500 cylinders, cones and spheres with
  six printed decimals, the eye 33 333.33 units away at a field of view of
  0.045 degrees, as such a modeller frames a 16-unit plant.
- real-phylogeny-far.ray: a phylogeny plotter's output: a tree of 64 leaves
  laid out on a grid like text, a sphere per node, cylinders for the
  elbow-shaped edges, seen from 3 333 units at 0.35 degrees.

- wild-vmd-molecule.ray: a molecular viewer's Rayshade export: `applysurf`
  before every primitive with `%3.2f` colours and the glued `transp
  0.00specpow 40.00` its format string writes, `%5f` numbers, discs capping
  every bond cylinder, `eyesep` and `maxdepth 10`, surfaces never named.
- wild-cpfg-plant.ray: an L-system modeller's Rayshade output: surfaces and
  headers inside `#ifndef NOSURFACES` / `#ifndef NOHEADERS`, the plant inside
  `#ifdef BBOX ... #else ... #endif`, a `grid 40 40 40` named object,
  `applysurf` switches, `%g` numbers (`1e-05`, `-0`), cone, cylinder, disc,
  poly and triangle statements split over lines, a hidden `sphere transp 1
  noshadow` closing the grid, and the instance placed by a 3x3 `transform`.
- wild-irit-include.ray and data/wild-irit.geom: a solid modeller's output:
  the surfaces and a texture `#define` first, the geometry `#include`d (named
  lists of `%10.7f` triangles with vertex normals, placed by `object SURFACE
  NAME texture ...`), and the view and light statements after all objects.

Deterministic (fixed seed).
usage: python3 tests/conformance/data/gen_real_scenes.py   (writes into tests/conformance/)
"""
import math
import os
import random

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.dirname(HERE)


def num(v):
    return "%.6f" % v


def vec(p):
    return " ".join(num(c) for c in p)


def lsystem(f):
    rng = random.Random(17)
    f.write("/* written by data/gen_real_scenes.py: an L-system plant seen from afar */\n")
    f.write("screen 96 96\nbackground 0.05 0.05 0.1\n")
    f.write("eyep 0.000000 -33333.330000 8.000000\nlookp 0.000000 0.000000 8.000000\n")
    f.write("up 0 0 1\nfov 0.045\n")
    f.write("light 1 directional 1.000000 -1.000000 1.500000\n")
    f.write("light 0.4 point -2000.000000 -3000.000000 4000.000000\n")
    f.write("surface bark ambient 0.1 0.07 0.03 diffuse 0.5 0.35 0.15\n")
    f.write("surface leaf ambient 0.02 0.1 0.02 diffuse 0.2 0.7 0.2 specular 0.2 0.2 0.2 specpow 12\n")
    f.write("surface bud ambient 0.1 0.02 0.05 diffuse 0.7 0.2 0.4\n")
    # A leaf: a flattened sphere on a short stalk, along +z.
    f.write("name leaf list\n")
    f.write("  cylinder bark 0.010000 0 0 0 0 0 0.150000\n")
    f.write("  sphere leaf 0.120000 0 0 0.250000 scale 1.000000 0.350000 1.000000\n")
    f.write("end\n")
    # A twig: a thin cone with leaves around it and a bud at its tip.
    f.write("name twig list\n")
    f.write("  cone bark 0.030000 0 0 0 0.012000 0 0 1.000000\n")
    for i in range(5):
        z = 0.2 + 0.17 * i
        a = 137.5 * i
        f.write("  object leaf rotate 1 0 0 55 rotate 0 0 1 %s translate 0 0 %s\n" % (num(a), num(z)))
    f.write("  sphere bud 0.025000 0 0 1.010000\n")
    f.write("end\n")
    count = [0]

    def branch(base, direction, length, radius, depth):
        top = [base[i] + direction[i] * length for i in range(3)]
        f.write("cylinder bark %s %s %s\n" % (num(radius), vec(base), vec(top)))
        f.write("sphere bark %s %s\n" % (num(radius), vec(top)))
        count[0] += 2
        if depth == 0:
            # Twigs point along `direction`: rotate +z onto it.
            theta = math.degrees(math.acos(max(-1.0, min(1.0, direction[2]))))
            phi = math.degrees(math.atan2(direction[1], direction[0]))
            s = 0.6 + 0.3 * rng.random()
            f.write("object twig scale %s %s %s rotate 0 1 0 %s rotate 0 0 1 %s translate %s\n"
                    % (num(s), num(s), num(s), num(theta), num(phi), vec(top)))
            count[0] += 12
            return
        for k in range(3):
            spread = math.radians(28 + 10 * rng.random())
            turn = math.radians(120 * k + 40 * rng.random())
            # A direction `spread` from `direction`, turned by `turn` about it.
            d = direction
            helper = [1.0, 0.0, 0.0] if abs(d[0]) < 0.9 else [0.0, 1.0, 0.0]
            u = [d[1] * helper[2] - d[2] * helper[1], d[2] * helper[0] - d[0] * helper[2],
                 d[0] * helper[1] - d[1] * helper[0]]
            ul = math.sqrt(sum(c * c for c in u))
            u = [c / ul for c in u]
            v = [d[1] * u[2] - d[2] * u[1], d[2] * u[0] - d[0] * u[2], d[0] * u[1] - d[1] * u[0]]
            nd = [math.cos(spread) * d[i]
                  + math.sin(spread) * (math.cos(turn) * u[i] + math.sin(turn) * v[i])
                  for i in range(3)]
            branch(top, nd, length * (0.72 + 0.06 * rng.random()), radius * 0.68, depth - 1)

    f.write("name plant list\n")
    branch([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], 4.5, 0.35, 5)
    f.write("end\n")
    f.write("object plant\n")
    f.write("disc bark 7.000000 0 0 0 0 0 1\n")
    return count[0]


def phylogeny(f):
    rng = random.Random(11)
    f.write("/* written by data/gen_real_scenes.py: a phylogeny plot seen from afar */\n")
    f.write("screen 96 96\nbackground 1 1 1\n")
    f.write("eyep 0.000000 -3333.000000 0.000000\nlookp 0.000000 0.000000 0.000000\n")
    f.write("up 0 0 1\nfov 0.35\n")
    f.write("light 1 directional 0.300000 -1.000000 0.500000\n")
    f.write("surface node ambient 0.15 0.05 0.05 diffuse 0.7 0.2 0.2 specular 0.3 0.3 0.3 specpow 20\n")
    f.write("surface leafnode ambient 0.05 0.05 0.15 diffuse 0.2 0.3 0.8\n")
    f.write("surface edge ambient 0.1 0.1 0.1 diffuse 0.3 0.3 0.3\n")
    f.write("surface label ambient 0.2 0.2 0.2 diffuse 0.1 0.1 0.1\n")
    leaves = 64
    spacing = 0.32
    # Leaves down the right-hand side, a "text" label of small spheres beside each.
    ys = [(leaves / 2 - i - 0.5) * spacing for i in range(leaves)]
    nodes = [(9.0, y) for y in ys]
    f.write("name tree list\n")
    for (x, y) in nodes:
        f.write("sphere leafnode 0.090000 %s 0.000000 %s\n" % (num(x), num(y)))
        for c in range(3 + rng.randrange(6)):
            f.write("sphere label 0.045000 %s 0.000000 %s\n" % (num(x + 0.3 + 0.12 * c), num(y)))
    level = nodes
    depth = 0
    while len(level) > 1:
        depth += 1
        nxt = []
        for i in range(0, len(level), 2):
            (xa, ya), (xb, yb) = level[i], level[i + 1]
            x = min(xa, xb) - 0.8 - 0.6 * rng.random()
            y = 0.5 * (ya + yb)
            # Elbow edges: along x from each child to the parent's x, then along z.
            for (cx, cy) in ((xa, ya), (xb, yb)):
                f.write("cylinder edge 0.025000 %s 0.000000 %s %s 0.000000 %s\n"
                        % (num(x), num(cy), num(cx), num(cy)))
            f.write("cylinder edge 0.025000 %s 0.000000 %s %s 0.000000 %s\n"
                    % (num(x), num(ya), num(x), num(yb)))
            f.write("sphere node 0.060000 %s 0.000000 %s\n" % (num(x), num(y)))
            nxt.append((x, y))
        level = nxt
    f.write("end\n")
    f.write("object tree translate -2.000000 0.000000 0.000000\n")


def vmd(f):
    rng = random.Random(5)
    f.write("/* Rayshade input script: vmdscene.ray\n")
    f.write("   Creation date: Thu Dec 17 12:00:00 2026\n")
    f.write("  ---------------------------- */\n\n\n")
    f.write("/* Define current view */\n")
    f.write("eyep 0.000000 0.000000 2.000000\nlookp 0.000000 0.000000 -1.000000\n")
    f.write("up 0.000000 1.000000 0.000000\nfov 45.000000\neyesep 0.060000\nmaxdepth 10\n")
    f.write("screen 96 96\n\n/* Light Definitions */\n")
    f.write("light 1.00 1.00 1.00 directional -0.100000 0.100000 1.000000\n")
    f.write("light 0.50 0.50 0.50 directional 1.000000 2.000000 0.500000\n")
    f.write("\n/* Set background color */\nbackground 0.00 0.00 0.00\n")
    f.write("\n/* Start object descriptions */\n")
    colours = [(0.25, 0.75, 0.75), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (1.0, 1.0, 0.0)]

    def applysurf(rgb):
        f.write("applysurf diffuse %3.2f %3.2f %3.2f specular %3.2f %3.2f %3.2f transp %3.2f"
                % (0.65 * rgb[0], 0.65 * rgb[1], 0.65 * rgb[2],
                   0.5 * rgb[0], 0.5 * rgb[1], 0.5 * rgb[2], 0.0))
        f.write("specpow %3.2f\n" % 40.0)

    # A chain molecule on a helix, in VMD's scaled screen units.
    atoms = []
    for i in range(24):
        a = 0.55 * i
        p = (0.45 * math.cos(a), -0.6 + 0.055 * i, -0.3 + 0.45 * math.sin(a))
        atoms.append((p, colours[rng.randrange(len(colours))]))
    f.write("\n/* VMD: Molecule 0 */\n")
    for p, c in atoms:
        applysurf(c)
        f.write("sphere %5f %5f %5f %5f\n" % (0.085 / 1.3, p[0], p[1], p[2]))
    for (a, ca), (b, _) in zip(atoms, atoms[1:]):
        m = [(a[i] + b[i]) / 2 for i in range(3)]
        for (u, v) in ((a, m), (m, b)):
            applysurf(ca if u is a else _)
            r = 0.03 / 1.3
            f.write("cylinder %5f %5f %5f %5f %5f %5f %5f\n" % (r, u[0], u[1], u[2], v[0], v[1], v[2]))
            f.write("disc %5f %5f %5f %5f %5f %5f %5f\n"
                    % (r, u[0], u[1], u[2], u[0] - v[0], u[1] - v[1], u[2] - v[2]))
            f.write("disc %5f %5f %5f %5f %5f %5f %5f\n"
                    % (r, v[0], v[1], v[2], v[0] - u[0], v[1] - u[1], v[2] - u[2]))
    f.write("\n/* End of File */\n")


def g(v):
    return "%g" % v


def cpfg(f):
    rng = random.Random(23)
    f.write("#ifndef NOSURFACES\n")
    f.write("surface s0 ambient 0.1 0.1 0.1 diffuse 0.3 0.2 0.1 specular 0 0 0 specpow 0\n")
    f.write("surface s1 ambient 0.05 0.1 0.05 diffuse 0.2 0.6 0.15 specular 0.2 0.2 0.2 specpow 10\n")
    f.write("surface s2 ambient 0.1 0.05 0.05 diffuse 0.8 0.3 0.4 specular 0.3 0.3 0.3 specpow 20\n")
    f.write("#endif\n#ifndef NOHEADERS\n")
    f.write("eyep 0.000000 -16.000000 5.000000\nlookp 0.000000 0.000000 3.500000\n")
    f.write("up 0.000000 0.000000 1.000000\nfov 30.000000\nscreen 96 96\n")
    f.write("background 0.200000 0.200000 0.300000\n\n")
    f.write("light 0.2 0.2 0.2 ambient\nlight 1 1 1 directional 0.5 -1 0.8\n#endif\n")
    f.write("\n#ifdef BBOX\nname plant\nbox -3 -3 0 3 3 8\n#else\n")
    f.write("name plant.orig\ngrid 40 40 40 \napplysurf s0\n")

    def segment(p, d, length, width, depth):
        q = [p[i] + d[i] * length for i in range(3)]
        top = width * 0.7
        f.write("cone s0 %s %s %s %s\n %s %s %s %s\n" % (g(width / 2), g(p[0]), g(p[1]), g(p[2]),
                                                        g(top / 2), g(q[0]), g(q[1]), g(q[2])))
        if depth == 0:
            f.write("applysurf s1\n")
            # A leaf: a triangle pair, as the modeller's polygons come out.
            n = (d[1], -d[0], 0.0)
            nl = math.sqrt(n[0] ** 2 + n[1] ** 2) or 1.0
            n = (n[0] / nl, n[1] / nl, 0.0)
            a = q
            b = [q[i] + 0.8 * d[i] + 0.4 * n[i] for i in range(3)]
            c = [q[i] + 1.4 * d[i] for i in range(3)]
            e = [q[i] + 0.8 * d[i] - 0.4 * n[i] for i in range(3)]
            f.write("poly s1 %s %s %s\n %s %s %s\n %s %s %s\n %s %s %s\n"
                    % tuple(g(v) for v in a + b + c + e))
            f.write("sphere s2 %s %s %s %s\n" % (g(0.12), g(c[0]), g(c[1]), g(c[2])))
            f.write("applysurf s0\n")
            return
        for k in range(2):
            ang = math.radians(30 + 15 * rng.random()) * (1 if k else -1)
            turn = math.radians(90 * rng.random())
            nd = [d[0] * math.cos(ang) + math.sin(ang) * math.cos(turn),
                  d[1] + math.sin(ang) * math.sin(turn),
                  d[2] * math.cos(ang)]
            nl = math.sqrt(sum(v * v for v in nd))
            nd = [v / nl for v in nd]
            segment(q, nd, length * 0.75, top, depth - 1)

    segment([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], 2.6, 0.5, 5)
    f.write("cylinder s0 0.25 0 0 -0.5\n 0 1e-05 0\n")
    f.write("disc s0 3 0 0 -0 0 0 1\n")
    f.write("sphere transp 1 noshadow 0.0001 0 0 0 end\n#endif\n\n")
    f.write("name plant object plant.orig scale 1 1 1\n\n")
    f.write("#ifndef NOHEADERS\nobject plant\n transform\n  1 0 0\n  0 1 0\n  0 0 1\n")
    f.write(" translate 0 0 0\n#endif\n")


def irit(f, geom):
    def surface_of_revolution(name, num, profile, nu=18, nv=10):
        geom.write("name RS%s%d list\n" % (name, num))
        grid = []
        for i in range(nu + 1):
            row = []
            for j in range(nv + 1):
                u = 2 * math.pi * i / nu
                (r, z), (dr, dz) = profile(j / nv)
                # The normal of the profile curve (dz, -dr) turned about z.
                nr, nz = dz, -dr
                nl = math.sqrt(nr * nr + nz * nz) or 1.0
                row.append(((r * math.cos(u), r * math.sin(u), z),
                            (nr / nl * math.cos(u), nr / nl * math.sin(u), nz / nl)))
            grid.append(row)
        for i in range(nu):
            for j in range(nv):
                quad = [grid[i][j], grid[i + 1][j], grid[i + 1][j + 1], grid[i][j + 1]]
                for tri in ((quad[0], quad[1], quad[2]), (quad[0], quad[2], quad[3])):
                    for k, (p, n) in enumerate(tri):
                        geom.write("%s %10.7f %10.7f %10.7f  %9.6f %9.6f %9.6f\n"
                                   % ("    triangle" if k == 0 else "\t    ",
                                      p[0], p[1], p[2], n[0], n[1], n[2]))
        geom.write("end\n")

    def vase(t):
        z = 2.4 * t
        r = 0.55 + 0.35 * math.sin(math.pi * t * 1.6) + 0.1 * t
        dr = 0.35 * math.pi * 1.6 * math.cos(math.pi * t * 1.6) + 0.1
        return (r, z), (dr, 2.4)

    def ring(t):
        a = 2 * math.pi * t
        return (1.6 + 0.18 * math.cos(a), 0.18 + 0.18 * math.sin(a)), (-math.sin(a), math.cos(a))

    header = ("/*\n * This file was automatically created from solid modeller data\n"
              " * (written by tests/conformance/data/gen_real_scenes.py).\n */\n\n")
    geom.write(header)
    surface_of_revolution("Vase", 1, vase)
    geom.write("object RSVaseSrfProp1 RSVase1 texture RSVase1TEXTURE\n\n")
    surface_of_revolution("Ring", 2, ring, nu=24, nv=8)
    geom.write("object RSRing2\n\n")
    f.write(header)
    f.write("surface RSVaseSrfProp1\n\tambient   0.0784  0.0392  0.0000\n")
    f.write("\tdiffuse   0.5490  0.2745  0.0000\n\tspecular  0.8000  0.8000  0.8000\n")
    f.write("\tspecpow 20 \n\n\n")
    f.write("#define RSVase1TEXTURE checker RSRingSrf scale 0.400000 0.400000 0.400000\n\n")
    f.write("surface RSRingSrf ambient 0.02 0.05 0.08 diffuse 0.15 0.35 0.55\n\n")
    f.write("#include \"data/wild-irit.geom\"\n\n")
    f.write("eyep   0  -7  4.5\nlookp  0  0  0.9\nup     0  0  1\nfov 32\nscreen 96 96\n\n")
    f.write("light 1 1 1 point 10 -30 10\n\n")


def main():
    with open(os.path.join(OUT, "real-lsystem-far.ray"), "w") as f:
        n = lsystem(f)
    print("real-lsystem-far.ray: about", n, "primitives")
    with open(os.path.join(OUT, "real-phylogeny-far.ray"), "w") as f:
        phylogeny(f)
    with open(os.path.join(OUT, "wild-vmd-molecule.ray"), "w") as f:
        vmd(f)
    with open(os.path.join(OUT, "wild-cpfg-plant.ray"), "w") as f:
        cpfg(f)
    with open(os.path.join(OUT, "wild-irit-include.ray"), "w") as f, \
            open(os.path.join(HERE, "wild-irit.geom"), "w") as geom:
        irit(f, geom)


main()
