"""Closed triangle meshes with known volumes and faces, for the physics tests and the
physics benchmarks: boxes, prisms, spheres, a concave tray; and an OBJ writer."""

import numpy as np


def _signed_volume(v, f):
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def box(lo, hi):
    """A closed box mesh, outward faces."""
    v = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    f = [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
         [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
    return v, np.array(f)


def prism(xz, depth):
    """A convex polygon of the x-z plane extruded over |y| ≤ depth/2, outward faces."""
    n = len(xz)
    v = np.array([[x, s * depth / 2, z] for s in (-1, 1) for x, z in xz])
    f = [[0, i, i + 1] for i in range(1, n - 1)] + [[n, n + i + 1, n + i] for i in range(1, n - 1)]
    for i in range(n):
        j = (i + 1) % n
        f += [[i, n + i, n + j], [i, n + j, j]]
    f = np.array(f)
    if _signed_volume(v, f) < 0:
        f = f[:, ::-1]
    return v, f


def icosphere(radius, levels=3):
    """A closed sphere mesh: an icosahedron subdivided `levels` times."""
    t = (1 + 5**0.5) / 2
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t),
         (0, -1, -t), (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
         (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
         (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    v = [np.array(p, float) / np.linalg.norm(p) for p in v]
    for _ in range(levels):
        mid, nf = {}, []

        def m(a, b, mid=mid):
            k = (min(a, b), max(a, b))
            if k not in mid:
                p = v[a] + v[b]
                v.append(p / np.linalg.norm(p))
                mid[k] = len(v) - 1
            return mid[k]

        for a, b, c in f:
            ab, bc, ca = m(a, b), m(b, c), m(c, a)
            nf += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        f = nf
    return np.array(v) * radius, np.array(f)


def tray(a, b, t, height):
    """A square tray, one closed surface: outer half-size a, pocket half-size b, floor t."""
    sq = lambda s, z: [(-s, -s, z), (s, -s, z), (s, s, z), (-s, s, z)]
    v = np.array(sq(a, 0) + sq(a, height) + sq(b, height) + sq(b, t))
    ob, ot, it, ib = (lambda i: i % 4), (lambda i: 4 + i % 4), (lambda i: 8 + i % 4), (lambda i: 12 + i % 4)
    quads = [[ob(0), ob(3), ob(2), ob(1)], [ib(0), ib(1), ib(2), ib(3)]]
    for i in range(4):
        j = i + 1
        quads += [[ob(i), ob(j), ot(j), ot(i)], [ot(i), ot(j), it(j), it(i)], [ib(j), ib(i), it(i), it(j)]]
    return v, np.array([[q[0], q[1], q[2]] for q in quads] + [[q[0], q[2], q[3]] for q in quads])


def write_obj(path, v, f):
    with open(path, "w") as out:
        out.writelines(f"v {float(x)!r} {float(y)!r} {float(z)!r}\n" for x, y, z in v)
        out.writelines(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in f)
    return path
