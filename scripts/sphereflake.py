#!/usr/bin/env python3
"""Writes a sphereflake in the Rayshade language, after Eric Haines' Standard
Procedural Databases "balls" scene (own code, same construction): a sphere with
nine spheres of a third its radius on it, recursively. Level n has
1 + 9 + ... + 9^n spheres (level 5: 66,430 spheres plus a floor; level 6: 597,871).

    python3 scripts/sphereflake.py LEVEL > flake.ray
"""
import math
import sys


def children(center, radius, axis):
    """Nine child spheres on the parent's upper side (six around the equator,
    three above), as (center, radius, axis) tuples."""
    ax = axis
    # An orthonormal frame around the axis.
    helper = (1.0, 0.0, 0.0) if abs(ax[0]) < 0.9 else (0.0, 1.0, 0.0)
    u = cross(ax, helper)
    u = scale(u, 1.0 / norm(u))
    v = cross(ax, u)
    r = radius / 3.0
    out = []
    for ring, count, elevation, phase in ((0, 6, 0.0, 0.0), (1, 3, math.radians(60.0), math.pi / 6.0)):
        for k in range(count):
            phi = phase + 2.0 * math.pi * k / count
            d = add(scale(add(scale(u, math.cos(phi)), scale(v, math.sin(phi))), math.cos(elevation)),
                    scale(ax, math.sin(elevation)))
            c = add(center, scale(d, radius + r))
            out.append((c, r, d))
    return out


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def scale(a, s):
    return (a[0] * s, a[1] * s, a[2] * s)


def norm(a):
    return math.sqrt(a[0] ** 2 + a[1] ** 2 + a[2] ** 2)


def main():
    level = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    print("/* Sphereflake, level %d (scripts/sphereflake.py). */" % level)
    print("screen 512 512\nsamples 2\neyep 2.1 -2.6 1.7\nlookp 0 0 0.3\nup 0 0 1\nfov 45")
    print("light 0.6 point 4 -3 6\nlight 0.5 directional -1 -1 2")
    print("surface shiny ambient 0.05 0.05 0.05 diffuse 0.6 0.55 0.45 specular 0.5 0.5 0.5 specpow 40 reflect 0.5")
    print("surface floor ambient 0.1 0.1 0.1 diffuse 0.5 0.5 0.55")
    print("plane floor 0 0 -0.5 0 0 1")
    stack = [((0.0, 0.0, 0.0), 0.5, (0.0, 0.0, 1.0), 0)]
    count = 0
    while stack:
        center, radius, axis, depth = stack.pop()
        print("sphere shiny %.7g %.7g %.7g %.7g" % (radius, center[0], center[1], center[2]))
        count += 1
        if depth < level:
            for c, r, d in children(center, radius, axis):
                stack.append((c, r, d, depth + 1))
    print("/* %d spheres */" % count)


if __name__ == "__main__":
    main()
