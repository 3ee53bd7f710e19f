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


def main():
    with open(os.path.join(OUT, "real-lsystem-far.ray"), "w") as f:
        n = lsystem(f)
    print("real-lsystem-far.ray: about", n, "primitives")
    with open(os.path.join(OUT, "real-phylogeny-far.ray"), "w") as f:
        phylogeny(f)


main()
