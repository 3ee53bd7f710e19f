"""Writes wild6-bar.poly, the faces of a twisted bar as a finite-element
post-processor writes them for Rayshade: one `poly idN` line per face (N is
the element block), its vertices in Fortran's 1PE13.5 format. Run from this
folder: python3 gen_wild6_data.py"""
import math


def fortran_e13(x):
    """Fortran 1PE13.5: d.dddddE+dd, right-justified in 13 columns."""
    if x == 0:
        text = "0.00000E+00"
    else:
        exponent = int(math.floor(math.log10(abs(x))))
        mantissa = x / 10**exponent
        if round(abs(mantissa), 5) >= 10:
            mantissa /= 10
            exponent += 1
        text = "%.5fE%+03d" % (mantissa, exponent)
    return text.rjust(13)


def twisted_bar(cells, twist):
    """Surface quads of a bar of cells x cells x 3cells hexahedra, twisted by
    `twist` radians per unit of height: (block, four corners) per face."""
    n, m = cells, 3 * cells
    point = {}
    for i in range(n + 1):
        for j in range(n + 1):
            for k in range(m + 1):
                x, y, z = i / n - 0.5, j / n - 0.5, k / m * 3 - 1.5
                a = twist * z
                point[i, j, k] = (x * math.cos(a) - y * math.sin(a),
                                  x * math.sin(a) + y * math.cos(a), z)
    p = point
    faces = []
    for j in range(n):
        for k in range(m):
            faces.append((1, [p[0, j, k], p[0, j, k + 1], p[0, j + 1, k + 1], p[0, j + 1, k]]))
            faces.append((1, [p[n, j, k], p[n, j + 1, k], p[n, j + 1, k + 1], p[n, j, k + 1]]))
    for i in range(n):
        for k in range(m):
            faces.append((2, [p[i, 0, k], p[i + 1, 0, k], p[i + 1, 0, k + 1], p[i, 0, k + 1]]))
            faces.append((2, [p[i, n, k], p[i, n, k + 1], p[i + 1, n, k + 1], p[i + 1, n, k]]))
    for i in range(n):
        for j in range(n):
            faces.append((3, [p[i, j, m], p[i + 1, j, m], p[i + 1, j + 1, m], p[i, j + 1, m]]))
            faces.append((3, [p[i, j, 0], p[i, j + 1, 0], p[i + 1, j + 1, 0], p[i + 1, j, 0]]))
    return faces


with open("wild6-bar.poly", "w") as out:
    for block, corners in twisted_bar(3, 2.5):
        out.write("poly id%d%s\n" % (block, "".join(fortran_e13(c) for v in corners for c in v)))
