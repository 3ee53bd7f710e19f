"""Writes the wild12- scenes: files as programs write them in small units.

- wild12-molecule-micrometres.ray: a molecule viewer's space-filling (CPK)
  output of a chain of 60 atoms written in units 10^4 times too large (atoms
  of radius 1.6e-4, the whole molecule about 10^-3 across): a `sphere` per
  atom in %g, one surface per element, a directional and a point light, a
  `grid`. Rayshade draws it as it draws the
  same file in units of 1 (its ray offsets are 10^-5 along the ray in double
  precision).
- wild12-small-glass.ray: a glass ball, a mirror-like box and a translucent
  ball over a checkered floor, all in units of 10^-3 (a modeller exporting
  in metres a scene measured in millimetres).

The scenes' text is committed, this script is how it was made. Run from this
folder: python3 gen_wild12_scenes.py
"""
import math
import os
import random

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.dirname(HERE)


def molecule(path, unit, n=60, seed=3):
    rng = random.Random(seed)
    atoms = []
    x = y = z = 0.0
    for _ in range(n):
        d = [rng.gauss(0, 1) for _ in range(3)]
        length = math.sqrt(sum(c * c for c in d))
        x += 1.5 * d[0] / length
        y += 1.5 * d[1] / length
        z += 1.5 * d[2] / length
        atoms.append((x, y, z, rng.choice("CCCNOS")))
    cx = sum(a[0] for a in atoms) / n
    cy = sum(a[1] for a in atoms) / n
    cz = sum(a[2] for a in atoms) / n
    atoms = [((a[0] - cx) * unit, (a[1] - cy) * unit, (a[2] - cz) * unit, a[3]) for a in atoms]
    extent = max(max(abs(c) for c in a[:3]) for a in atoms)
    colours = {"C": (0.5, 0.5, 0.5), "N": (0.2, 0.2, 0.9), "O": (0.9, 0.1, 0.1), "S": (0.9, 0.9, 0.1)}
    with open(path, "w") as f:
        f.write("/* space-filling model, units of 1e-4 */\n")
        f.write("screen 96 96\neyep 0 0 %g\nlookp 0 0 0\nup 0 1 0\nfov 40\nbackground 0 0 0\n" % (extent * 3.2))
        f.write("light 1 1 1 directional 1 1 1\nlight 0.3 0.3 0.3 point %g %g %g\n"
                % (-extent * 3, extent * 2, extent * 4))
        for k, c in colours.items():
            f.write("surface atom%s ambient %g %g %g diffuse %g %g %g specular .6 .6 .6 specpow 40\n"
                    % (k, c[0] * .2, c[1] * .2, c[2] * .2, c[0] * .8, c[1] * .8, c[2] * .8))
        f.write("grid 6 6 6\n")
        for a in atoms:
            f.write("sphere atom%s %g %g %g %g\n" % (a[3], 1.6 * unit, a[0], a[1], a[2]))
        f.write("end\n")


def small_glass(path, u):
    def s(*v):
        return " ".join("%g" % (c * u) for c in v)
    with open(path, "w") as f:
        f.write("/* a modeller's export in metres of a scene measured in millimetres */\n")
        f.write("screen 80 60\neyep %s\nlookp %s\nup 0 0 1\nfov 40\n" % (s(0, -8, 3), s(0, 0, 1)))
        f.write("light 0.8 point %s\nlight 0.4 point %s\nlight 0.2 ambient\n" % (s(4, -5, 7), s(-4, -3, 6)))
        f.write("surface glass ambient 0 0 0 diffuse 0.05 0.05 0.05 specular 0.8 0.8 0.8 specpow 80 "
                "reflect 0.1 transp 0.85 index 1.5\n")
        f.write("surface mirror ambient 0.05 0.05 0.05 diffuse 0.2 0.2 0.3 specular 0.6 0.6 0.6 specpow 40 reflect 0.6\n")
        f.write("surface skin ambient 0.1 0.05 0.05 diffuse 0.5 0.2 0.2 specular 0.3 0.3 0.3 specpow 20 "
                "transp 0.3 index 1.1 translu 0.5 1 0.8 0.8 5\n")
        f.write("surface red ambient 0.1 0 0 diffuse 0.7 0.1 0.1 specular 0.5 0.5 0.5 specpow 30\n")
        f.write("surface floor ambient 0.1 0.1 0.1 diffuse 0.6 0.6 0.6\n")
        f.write("sphere glass %s %s\n" % (s(1), s(-1.8, 0, 1)))
        f.write("sphere red %s %s\n" % (s(0.4), s(-1.8, 1.6, 0.4)))
        f.write("box mirror %s %s\n" % (s(-0.7, -0.7, 0), s(0.7, 0.7, 1.4)))
        f.write("sphere skin %s %s\n" % (s(0.6), s(2, -1, 0.6)))
        # The floor lies off the checker's cell boundaries (z = 0 is one, where
        # Rayshade's roundoff mixes cells ray by ray: round 4).
        f.write("plane floor %s 0 0 1 texture checker red scale %s\n" % (s(0, 0, -0.2), s(0.7, 0.7, 0.7)))


molecule(os.path.join(OUT, "wild12-molecule-micrometres.ray"), 1e-4)
small_glass(os.path.join(OUT, "wild12-small-glass.ray"), 1e-3)
