#!/usr/bin/env python3
"""Writes the gen-*.ray conformance scenes: files in the style of programs that
emit Rayshade (an L-system plant modeller, a tree plotter, a molecule viewer):
thousands of spheres and cylinders with printed floats, nested named objects,
everything on one line or one object per line. Deterministic (fixed seed).

usage: python3 tests/conformance/data/gen_scenes.py   (writes into tests/conformance/)
"""
import math
import os
import random

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.dirname(HERE)

HEADER = """/* written by data/gen_scenes.py */
screen 96 96
background 0.1 0.1 0.15
light 1 directional 1 -1 1.5
light 0.4 point -20 -30 40
"""


def fmt(v):
    # Printed floats as generators print them: %f, with the odd -0.000000.
    return "%f" % v


def plant(f):
    """An L-system-like plant: a named internode instanced recursively, each
    level a named object built of the previous one."""
    rnd = random.Random(7)
    f.write(HEADER)
    f.write("eyep 0 -30 8\nlookp 0 0 6\nup 0 0 1\nfov 35\n")
    f.write("surface bark ambient 0.1 0.07 0.03 diffuse 0.5 0.35 0.15\n")
    f.write("surface leaf ambient 0.02 0.1 0.02 diffuse 0.2 0.7 0.2 specular 0.2 0.2 0.2 specpow 8\n")
    f.write("name l0 list cylinder bark 0.12 0 0 0 0 0 1 sphere leaf 0.3 0 0 1.1 end\n")
    for level in range(1, 6):
        f.write("name l%d list\n" % level)
        f.write("  cylinder bark %s 0 0 0 0 0 1.5\n" % fmt(0.12 + 0.06 * level))
        for k in range(3):
            tilt = 30 + rnd.uniform(-8, 8)
            turn = k * 120 + rnd.uniform(-20, 20)
            s = 0.75 + rnd.uniform(-0.05, 0.05)
            f.write("  object l%d scale %s %s %s rotate 1 0 0 %s rotate 0 0 1 %s translate 0 0 1.5\n"
                    % (level - 1, fmt(s), fmt(s), fmt(s), fmt(tilt), fmt(turn)))
        f.write("end\n")
    f.write("object l5\n")
    f.write("surface ground ambient 0.05 0.05 0.05 diffuse 0.4 0.35 0.3\n")
    f.write("plane ground 0 0 0 0 0 1\n")


def segments(f):
    """A plotter's tree of line segments: thousands of printed-float cylinders
    with spheres at the joints, one object per line, no grouping."""
    rnd = random.Random(11)
    f.write(HEADER)
    f.write("eyep 0 -40 25\nlookp 0 0 3\nup 0 0 1\nfov 40\n")
    f.write("surface s1 ambient 0.1 0.1 0.1 diffuse 0.7 0.6 0.3 specular 0.3 0.3 0.3 specpow 20\n")
    f.write("surface s2 ambient 0.1 0.02 0.02 diffuse 0.7 0.2 0.2\n")
    stack = [((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 6.0, 0)]
    count = 0
    while stack and count < 3000:
        (p, d, length, depth) = stack.pop()
        q = tuple(p[i] + d[i] * length for i in range(3))
        r = 0.5 * 0.7 ** depth
        f.write("cylinder s1 %s %s %s %s %s %s %s\n" % ((fmt(r),) + tuple(fmt(c) for c in p + q)))
        f.write("sphere s2 %s %s %s %s\n" % ((fmt(r * 1.3),) + tuple(fmt(c) for c in q)))
        count += 2
        if depth < 9:
            for _ in range(2):
                theta = rnd.uniform(0.3, 0.8)
                phi = rnd.uniform(0, 2 * math.pi)
                nd = (d[0] + math.sin(theta) * math.cos(phi), d[1] + math.sin(theta) * math.sin(phi),
                      d[2] * math.cos(theta))
                n = math.sqrt(sum(c * c for c in nd))
                stack.append((q, tuple(c / n for c in nd), length * 0.72, depth + 1))
    f.write("surface ground ambient 0.05 0.05 0.05 diffuse 0.4 0.4 0.4\n")
    f.write("plane ground 0 0 0 0 0 1\n")


def molecule(f):
    """Ball-and-stick: spheres and bonds in a grid, tiny negative radii printed
    as -0.000000 by %f would be refused by Rayshade, so a generator's rounding
    error shows up in coordinates instead."""
    rnd = random.Random(3)
    f.write(HEADER)
    f.write("eyep 0 -25 10\nlookp 0 0 0\nup 0 0 1\nfov 40\n")
    for i, c in enumerate([(0.8, 0.8, 0.8), (0.8, 0.1, 0.1), (0.1, 0.2, 0.8)]):
        f.write("surface a%d ambient %s %s %s diffuse %s %s %s specular 0.5 0.5 0.5 specpow 40\n"
                % ((i,) + tuple(fmt(0.1 * x) for x in c) + tuple(fmt(x) for x in c)))
    f.write("surface bond ambient 0.05 0.05 0.05 diffuse 0.5 0.5 0.5\n")
    atoms = []
    f.write("grid 8 8 8\n")
    for _ in range(300):
        p = tuple(rnd.uniform(-6, 6) for _ in range(3))
        kind = rnd.randrange(3)
        atoms.append(p)
        f.write("sphere a%d %s %s %s %s\n" % ((kind, fmt(0.4 + 0.2 * kind)) + tuple(fmt(c) for c in p)))
    for i, p in enumerate(atoms):
        for q in atoms[i + 1:]:
            if 0.1 < math.dist(p, q) < 2.2:
                f.write("cylinder bond 0.12 %s %s %s %s %s %s\n" % tuple(fmt(c) for c in p + q))
    f.write("end\n")


for name, fn in [("gen-plant", plant), ("gen-segments", segments), ("gen-molecule", molecule)]:
    with open(os.path.join(OUT, name + ".ray"), "w") as f:
        fn(f)
