#!/usr/bin/env python3
"""Write the built-in hexdom shapes (sphere, DARPA SUBOFF hull) as ASCII STL.

hexdom has no surface writer, so the peers (snappyHexMesh, gmsh) get the
body from this script: the sphere as hexdom builds it, a cube-sphere (six
equi-angular grids whose sides are at most the wall size, each square split
along its shorter diagonal), and the SUBOFF hull as a surface of revolution of the
published profile (shared/reference/suboff.md, Table 1 of DTRC/SHD-1298-01)
with rings spaced at the wall size, finer near the tips where the radius is
small. Triangles are oriented with outward normals.

Usage: surface_stl.py sphere CX CY CZ RADIUS SIZE OUT.stl
       surface_stl.py suboff SIZE OUT.stl
"""

import math
import sys


def cube_sphere(center, radius, size):
    """Six equi-angular n x n grids on the cube's faces, projected onto the
    sphere; n is the fewest whose grid sides (chords of pi/(2n)) are at most
    the size. Each square becomes two triangles along its shorter diagonal."""
    n = 1
    while 2.0 * radius * math.sin(math.pi / (4.0 * n)) > size:
        n += 1
    index = {}
    points = []

    def point(d):
        norm = math.sqrt(sum(c * c for c in d))
        q = tuple(center[i] + radius * d[i] / norm for i in range(3))
        key = tuple(round(c, 9) for c in q)
        if key not in index:
            index[key] = len(points)
            points.append(q)
        return index[key]

    tris = []
    for axis in range(3):
        for sgn in (1.0, -1.0):
            # (u, v, w) right-handed with w the outward face normal.
            u_ax, v_ax = (axis + 1) % 3, (axis + 2) % 3
            if sgn < 0:
                u_ax, v_ax = v_ax, u_ax

            def at(i, j):
                d = [0.0, 0.0, 0.0]
                d[axis] = sgn
                d[u_ax] = math.tan(-math.pi / 4 + math.pi / 2 * i / n)
                d[v_ax] = math.tan(-math.pi / 4 + math.pi / 2 * j / n)
                return d
            grid = {(i, j): point(at(i, j)) for i in range(n + 1) for j in range(n + 1)}
            for i in range(n):
                for j in range(n):
                    a, b = grid[(i, j)], grid[(i + 1, j)]
                    c, d = grid[(i + 1, j + 1)], grid[(i, j + 1)]
                    if dist(points[a], points[c]) <= dist(points[b], points[d]):
                        tris += [(a, b, c), (a, c, d)]
                    else:
                        tris += [(a, b, d), (b, c, d)]
    return points, tris


def dist(p, q):
    return math.sqrt(sum((p[i] - q[i]) ** 2 for i in range(3)))


FT = 0.3048
R_MAX = 5.0 / 6.0
LENGTH = 14.291667


def suboff_radius_ft(x):
    """SUBOFF bare-hull radius (ft) at x (ft from the bow)."""
    if x <= 0.0 or x >= LENGTH:
        return 0.0
    if x <= 3.333333:
        a = 0.3 * x - 1.0
        v = (1.126395101 * x * a ** 4 + 0.442874707 * x * x * a ** 3
             + 1.0 - a ** 4 * (1.2 * x + 1.0))
        return R_MAX * max(v, 0.0) ** (1.0 / 2.1)
    if x <= 10.645833:
        return R_MAX
    if x <= 13.979167:
        rh, k0, k1 = 0.1175, 10.0, 44.6244
        xi = (13.979167 - x) / 3.333333
        v = (rh * rh + rh * k0 * xi ** 2
             + (20 - 20 * rh * rh - 4 * rh * k0 - k1 / 3) * xi ** 3
             + (-45 + 45 * rh * rh + 6 * rh * k0 + k1) * xi ** 4
             + (36 - 36 * rh * rh - 4 * rh * k0 - k1) * xi ** 5
             + (-10 + 10 * rh * rh + rh * k0 + k1 / 3) * xi ** 6)
        return R_MAX * math.sqrt(max(v, 0.0))
    return 0.1175 * R_MAX * math.sqrt(max(1.0 - (3.2 * x - 44.733333) ** 2, 0.0))


def suboff(size):
    """Surface of revolution about +x, bow at the origin, in metres."""
    # Dense profile (x, r, arc length) in metres.
    m = 20000
    prof = []
    s = 0.0
    for i in range(m + 1):
        x = LENGTH * i / m
        r = suboff_radius_ft(x) * FT
        xm = x * FT
        if prof:
            s += math.hypot(xm - prof[-1][0], r - prof[-1][1])
        prof.append((xm, r, s))
    total = s
    # Ring spacing: the wall size, or less near the tips (a fraction of
    # the local radius plus a floor), so the blunt ends stay round.
    def h_at(r):
        return min(size, max(size / 8.0, 0.5 * r + size / 8.0))
    rings_s = [0.0]
    j = 0
    while True:
        cur = rings_s[-1]
        while j + 1 < len(prof) and prof[j + 1][2] < cur:
            j += 1
        h = h_at(prof[j][1])
        nxt = cur + h
        if nxt >= total - 0.5 * h:
            break
        rings_s.append(nxt)
    rings_s.append(total)
    # Profile point at each ring's arc length.
    rings = []
    j = 0
    for sv in rings_s:
        while j + 1 < len(prof) and prof[j + 1][2] < sv:
            j += 1
        a, b = prof[j], prof[min(j + 1, len(prof) - 1)]
        f = 0.0 if b[2] == a[2] else min(max((sv - a[2]) / (b[2] - a[2]), 0.0), 1.0)
        rings.append((a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])))
    rings[0] = (0.0, 0.0)
    rings[-1] = (LENGTH * FT, 0.0)
    points = []
    ring_ids = []
    for k, (x, r) in enumerate(rings):
        if k == 0 or k == len(rings) - 1:
            ring_ids.append([len(points)])
            points.append((x, 0.0, 0.0))
            continue
        n = max(6, math.ceil(2.0 * math.pi * r / size))
        ids = []
        for i in range(n):
            th = 2.0 * math.pi * i / n
            ids.append(len(points))
            points.append((x, r * math.cos(th), r * math.sin(th)))
        ring_ids.append(ids)
    tris = []
    # Outward normal: rings advance along +x and angles turn +y -> +z, so
    # (next ring, this ring) ordering below gives normals pointing away
    # from the axis.
    for k in range(len(ring_ids) - 1):
        A, B = ring_ids[k], ring_ids[k + 1]
        if len(A) == 1:
            for i in range(len(B)):
                tris.append((A[0], B[(i + 1) % len(B)], B[i]))
            continue
        if len(B) == 1:
            for i in range(len(A)):
                tris.append((A[i], A[(i + 1) % len(A)], B[0]))
            continue
        # Merge-walk the two rings by angle.
        na, nb = len(A), len(B)
        i = j = 0
        while i < na or j < nb:
            ta = (i + 1) / na
            tb = (j + 1) / nb
            if j >= nb or (i < na and ta <= tb):
                tris.append((A[i % na], A[(i + 1) % na], B[j % nb]))
                i += 1
            else:
                tris.append((A[i % na], B[(j + 1) % nb], B[j % nb]))
                j += 1
    return points, tris


def write_stl(path, name, points, tris):
    """ASCII STL with facet normals."""
    with open(path, "w") as f:
        f.write(f"solid {name}\n")
        for a, b, c in tris:
            pa, pb, pc = points[a], points[b], points[c]
            u = [pb[i] - pa[i] for i in range(3)]
            v = [pc[i] - pa[i] for i in range(3)]
            nx = u[1] * v[2] - u[2] * v[1]
            ny = u[2] * v[0] - u[0] * v[2]
            nz = u[0] * v[1] - u[1] * v[0]
            ln = math.sqrt(nx * nx + ny * ny + nz * nz) or 1.0
            f.write(f"facet normal {nx/ln:.6e} {ny/ln:.6e} {nz/ln:.6e}\n outer loop\n")
            for p in (pa, pb, pc):
                f.write(f"  vertex {p[0]:.9e} {p[1]:.9e} {p[2]:.9e}\n")
            f.write(" endloop\nendfacet\n")
        f.write(f"endsolid {name}\n")


def main(argv):
    if len(argv) == 8 and argv[1] == "sphere":
        c = tuple(float(v) for v in argv[2:5])
        pts, tris = cube_sphere(c, float(argv[5]), float(argv[6]))
        write_stl(argv[7], "body", pts, tris)
    elif len(argv) == 4 and argv[1] == "suboff":
        pts, tris = suboff(float(argv[2]))
        write_stl(argv[3], "body", pts, tris)
    else:
        sys.stderr.write(__doc__)
        return 2
    print(f"{argv[-1]}: {len(pts)} points, {len(tris)} triangles")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
