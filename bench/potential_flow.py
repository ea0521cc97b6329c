#!/usr/bin/env python3
"""Potential flow round the sphere on a hexdom case, judged against the exact
solution: max |U|/U_inf on the sphere is 1.5.

    bench/potential_flow.py [--gauss-linear] CASE_DIR [WALL_PATCH]

Writes 0/U and 0/p into CASE_DIR (inlet U = (1 0 0), outlet p = 0, the
sphere slip, the sides as they are: symmetry), sets the laplacian and snGrad
schemes to full non-orthogonal correction (with --gauss-linear, also the
default gradient to `Gauss linear` instead of the case's own, hexdom's
`leastSquares`: the figure a case folder with its own fvSchemes would give),
runs Debian's potentialFoam
with -writephi, and reconstructs each cell's velocity from the face fluxes by
least squares, U = (sum S S^T/|S|)^-1 sum S phi/|S| (v1912's potentialFoam
writes a wrong U on cells that are not axis-aligned; its fluxes are right).
Prints the largest |U| over the cells on the wall patch, and the mean error
against the exact velocity at those cells' centres. Reads ascii or binary
polyMesh files; Python's standard library only.
"""
import math
import os
import re
import struct
import subprocess
import sys

HEADER = "FoamFile\n{\n    version 2.0;\n    format ascii;\n    class %s;\n    object %s;\n}\n"


def write_fields(case, wall):
    os.makedirs(os.path.join(case, "0"), exist_ok=True)
    u = {"inlet": "type fixedValue; value uniform (1 0 0);", "outlet": "type zeroGradient;",
         wall: "type slip;"}
    p = {"inlet": "type zeroGradient;", "outlet": "type fixedValue; value uniform 0;",
         wall: "type zeroGradient;"}
    for name, cls, dims, init, bcs in (("U", "volVectorField", "[0 1 -1 0 0 0 0]", "(0 0 0)", u),
                                       ("p", "volScalarField", "[0 2 -2 0 0 0 0]", "0", p)):
        with open(os.path.join(case, "0", name), "w") as f:
            f.write(HEADER % (cls, name))
            f.write(f"dimensions {dims};\ninternalField uniform {init};\nboundaryField\n{{\n")
            for patch, bc in bcs.items():
                f.write(f"    {patch} {{ {bc} }}\n")
            # Every other patch keeps its constraint type (symmetry sides).
            f.write('    ".*" { type symmetry; }\n}\n')


def full_correction(case):
    """The case's laplacian and snGrad schemes with full non-orthogonal
    correction (hexdom writes `limited corrected 0.5`, a robust default for
    RANS; the accuracy figure is taken with the exact correction)."""
    path = os.path.join(case, "system", "fvSchemes")
    with open(path) as f:
        text = f.read()
    text = text.replace("Gauss linear limited corrected 0.5", "Gauss linear corrected")
    text = text.replace("limited corrected 0.5", "corrected")
    with open(path, "w") as f:
        f.write(text)


def gauss_linear(case):
    """The case's default gradient scheme set to `Gauss linear`."""
    path = os.path.join(case, "system", "fvSchemes")
    with open(path) as f:
        text = f.read()
    text = re.sub(r"(gradSchemes\s*\{\s*default\s+)[^;]*;", r"\1Gauss linear;", text)
    with open(path, "w") as f:
        f.write(text)


def foam_list(path):
    """The text of a polyMesh file's list, after its count."""
    with open(path) as f:
        text = f.read()
    text = text[text.index("}", text.index("FoamFile")) + 1:]
    m = re.search(r"(\d+)\s*\(", text)
    return int(m.group(1)), text[m.end():]


def foam_binary_lists(path, sizes):
    """The binary lists of a polyMesh file as raw bytes, one per entry of
    `sizes` (each list's item size in bytes: a faceCompactList holds two
    lists): after the header, `N` then `(` N items `)`, or a bare `N` when
    the list is empty."""
    with open(path, "rb") as f:
        data = f.read()
    pos = data.index(b"}", data.index(b"FoamFile")) + 1
    # A count, after blanks and `//` comment lines (the header's rule).
    count = re.compile(rb"(?:\s|//[^\n]*\n)*(\d+)\s*")
    out = []
    for size in sizes:
        m = count.match(data, pos)
        n = int(m.group(1))
        pos = m.end()
        if n == 0 or data[pos:pos + 1] != b"(":
            out.append((n, b""))
            continue
        out.append((n, data[pos + 1:pos + 1 + n * size]))
        pos += 1 + n * size
        if data[pos:pos + 1] != b")":
            raise ValueError(f"{path}: list of {n} items of {size} bytes not closed")
        pos += 1
    return out


def is_binary(path):
    with open(path, "rb") as f:
        head = f.read(2048)
    return re.search(rb"format\s+binary", head) is not None


def read_mesh(case):
    pm = os.path.join(case, "constant", "polyMesh")
    if is_binary(os.path.join(pm, "points")):
        (n, b), = foam_binary_lists(os.path.join(pm, "points"), [24])
        xs = struct.unpack(f"<{3 * n}d", b)
        pts = [xs[3 * i:3 * i + 3] for i in range(n)]
        (no, bo), (nv, bv) = foam_binary_lists(os.path.join(pm, "faces"), [4, 4])
        off = struct.unpack(f"<{no}i", bo)
        verts = struct.unpack(f"<{nv}i", bv)
        faces = [list(verts[off[i]:off[i + 1]]) for i in range(no - 1)]
        (n, b), = foam_binary_lists(os.path.join(pm, "owner"), [4])
        owner = list(struct.unpack(f"<{n}i", b))
        (n, b), = foam_binary_lists(os.path.join(pm, "neighbour"), [4])
        neighbour = list(struct.unpack(f"<{n}i", b))
    else:
        n, t = foam_list(os.path.join(pm, "points"))
        pts = [tuple(map(float, s.split())) for s in re.findall(r"\(([^()]*)\)", t)[:n]]
        n, t = foam_list(os.path.join(pm, "faces"))
        faces = [list(map(int, s.split())) for s in re.findall(r"\d+\(([^()]*)\)", t)[:n]]
        n, t = foam_list(os.path.join(pm, "owner"))
        owner = list(map(int, t.split(")")[0].split()))[:n]
        n, t = foam_list(os.path.join(pm, "neighbour"))
        neighbour = list(map(int, t.split(")")[0].split()))[:n]
    with open(os.path.join(pm, "boundary")) as f:
        bnd = f.read()
    patches = {m.group(1): (int(m.group(3)), int(m.group(2))) for m in
               re.finditer(r"(\w+)\s*\{[^}]*?nFaces\s+(\d+);\s*startFace\s+(\d+);", bnd)}
    return pts, faces, owner, neighbour, patches


def read_phi(case, n_internal, patches):
    with open(os.path.join(case, "0", "phi")) as f:
        text = f.read()
    m = re.search(r"internalField\s+nonuniform\s+List<scalar>\s*(\d+)\s*\(", text)
    rest = text[m.end():]
    phi = list(map(float, rest[:rest.index(")")].split()))
    assert len(phi) == n_internal, (len(phi), n_internal)
    bf = text[text.index("boundaryField"):]
    out = {}
    for name, (start, size) in patches.items():
        blk = bf[bf.index(name):]
        blk = blk[:blk.index("}")]
        mm = re.search(r"value\s+nonuniform\s+List<scalar>\s*\d+\s*\(([^)]*)\)", blk)
        if mm:
            vals = list(map(float, mm.group(1).split()))
        else:
            mu = re.search(r"value\s+uniform\s+([-\d.eE+]+)", blk)
            vals = [float(mu.group(1)) if mu else 0.0] * size
        for k in range(size):
            out[start + k] = vals[k]
    return phi, out


def area_vector(pts, f):
    """The face's area vector by triangles about its average point."""
    c = [sum(pts[v][k] for v in f) / len(f) for k in range(3)]
    s = [0.0, 0.0, 0.0]
    for i in range(len(f)):
        a, b = pts[f[i]], pts[f[(i + 1) % len(f)]]
        u = [a[k] - c[k] for k in range(3)]
        w = [b[k] - c[k] for k in range(3)]
        s[0] += 0.5 * (u[1] * w[2] - u[2] * w[1])
        s[1] += 0.5 * (u[2] * w[0] - u[0] * w[2])
        s[2] += 0.5 * (u[0] * w[1] - u[1] * w[0])
    return s


def solve3(a, b):
    """Solves the symmetric 3x3 system a (xx xy xz yy yz zz) u = b."""
    xx, xy, xz, yy, yz, zz = a
    det = xx * (yy * zz - yz * yz) - xy * (xy * zz - yz * xz) + xz * (xy * yz - yy * xz)
    inv = (yy * zz - yz * yz, xz * yz - xy * zz, xy * yz - xz * yy,
           xx * zz - xz * xz, xz * xy - xx * yz, xx * yy - xy * xy)
    return [(inv[0] * b[0] + inv[1] * b[1] + inv[2] * b[2]) / det,
            (inv[1] * b[0] + inv[3] * b[1] + inv[4] * b[2]) / det,
            (inv[2] * b[0] + inv[4] * b[1] + inv[5] * b[2]) / det]


def exact_speed(x, radius):
    """|U| of potential flow (U_inf = 1 along x) round a sphere at the origin."""
    r = math.sqrt(sum(t * t for t in x))
    ct = x[0] / r
    ur = (1 - radius ** 3 / r ** 3) * ct
    ut = (1 + radius ** 3 / (2 * r ** 3)) * math.sqrt(max(0.0, 1 - ct * ct))
    return math.hypot(ur, ut)


def main(argv):
    args = [a for a in argv[1:] if a != "--gauss-linear"]
    if not args:
        print(__doc__)
        return 2
    case = args[0]
    wall = args[1] if len(args) > 1 else "sphere"
    write_fields(case, wall)
    full_correction(case)
    if "--gauss-linear" in argv:
        gauss_linear(case)
    env = dict(os.environ, WM_PROJECT_DIR="/usr/share/openfoam")
    with open(os.path.join(case, "log.potentialFoam"), "w") as log:
        rc = subprocess.call(["potentialFoam", "-writephi"], cwd=case, env=env,
                             stdout=log, stderr=subprocess.STDOUT)
    if rc != 0:
        print(f"potentialFoam failed (exit {rc}); see {case}/log.potentialFoam")
        return 1
    pts, faces, owner, neighbour, patches = read_mesh(case)
    n_int = len(neighbour)
    phi, phib = read_phi(case, n_int, patches)
    start, size = patches[wall]
    on_wall = {owner[f] for f in range(start, start + size)}
    a = {c: [0.0] * 6 for c in on_wall}
    b = {c: [0.0] * 3 for c in on_wall}
    verts = {c: set() for c in on_wall}
    for f, fv in enumerate(faces):
        cells = [owner[f]] + ([neighbour[f]] if f < n_int else [])
        if not any(c in on_wall for c in cells):
            continue
        s = area_vector(pts, fv)
        mag = math.sqrt(sum(t * t for t in s))
        ph = phi[f] if f < n_int else phib.get(f, 0.0)
        for c in cells:
            if c not in on_wall:
                continue
            m, r = a[c], b[c]
            m[0] += s[0] * s[0] / mag
            m[1] += s[0] * s[1] / mag
            m[2] += s[0] * s[2] / mag
            m[3] += s[1] * s[1] / mag
            m[4] += s[1] * s[2] / mag
            m[5] += s[2] * s[2] / mag
            for k in range(3):
                r[k] += s[k] * ph / mag
            verts[c].update(fv)
    # The sphere's radius: the wall faces' points are on it.
    wall_pts = {v for f in range(start, start + size) for v in faces[f]}
    radius = sum(math.sqrt(sum(t * t for t in pts[v])) for v in wall_pts) / len(wall_pts)
    speeds, errors = [], []
    for c in sorted(on_wall):
        u = solve3(a[c], b[c])
        speed = math.sqrt(sum(t * t for t in u))
        x = [sum(pts[v][k] for v in verts[c]) / len(verts[c]) for k in range(3)]
        speeds.append(speed)
        errors.append(abs(speed - exact_speed(x, radius)))
    umax = max(speeds)
    grad = "Gauss linear" if "--gauss-linear" in argv else "the case's"
    print(f"potential flow ({grad} gradients), {case}: {len(on_wall)} cells on `{wall}` (radius {radius:.4f}); "
          f"max |U|/U_inf = {umax:.4f} (exact 1.5 on the wall, {100 * (umax / 1.5 - 1):+.2f}%); "
          f"mean |U| error against the exact flow at the cell centres {sum(errors) / len(errors):.4f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
