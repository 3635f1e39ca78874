#!/usr/bin/env python3
"""Regenerates the primitive meshes in models/ (binary STL, metres).

Usage: scripts/make_models.py [models_dir]. Deterministic: same bytes every run.
The sizes are documented in models/README.md.
"""
import math
import struct
import sys


def write_stl(path, vertices, triangles):
    with open(path + ".tmp", "wb") as f:
        f.write(b"graspsim binary STL".ljust(80, b"\0"))
        f.write(struct.pack("<I", len(triangles)))
        for a, b, c in triangles:
            pa, pb, pc = vertices[a], vertices[b], vertices[c]
            u = [pb[i] - pa[i] for i in range(3)]
            v = [pc[i] - pa[i] for i in range(3)]
            n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
            ln = math.sqrt(sum(x * x for x in n)) or 1.0
            f.write(struct.pack("<3f", *[x / ln for x in n]))
            for p in (pa, pb, pc):
                f.write(struct.pack("<3f", *p))
            f.write(b"\0\0")
    import os
    os.replace(path + ".tmp", path)


def box(sx, sy, sz):
    h = (sx / 2, sy / 2, sz / 2)
    v = [((h[0] if i & 1 else -h[0]), (h[1] if i & 2 else -h[1]), (h[2] if i & 4 else -h[2])) for i in range(8)]
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    t = []
    for q in quads:
        t += [(q[0], q[1], q[2]), (q[0], q[2], q[3])]
    return v, t


def cylinder(r, length, n):
    h = length / 2
    v = []
    for i in range(n):
        a = 2 * math.pi * i / n
        v += [(r * math.cos(a), r * math.sin(a), -h), (r * math.cos(a), r * math.sin(a), h)]
    bottom, top = len(v), len(v) + 1
    v += [(0, 0, -h), (0, 0, h)]
    t = []
    for i in range(n):
        j = (i + 1) % n
        b0, t0, b1, t1 = 2 * i, 2 * i + 1, 2 * j, 2 * j + 1
        t += [(b0, b1, t1), (b0, t1, t0), (bottom, b1, b0), (top, t0, t1)]
    return v, t


def icosphere(r, subdivisions):
    g = (1 + math.sqrt(5)) / 2
    base = [(-1, g, 0), (1, g, 0), (-1, -g, 0), (1, -g, 0), (0, -1, g), (0, 1, g),
            (0, -1, -g), (0, 1, -g), (g, 0, -1), (g, 0, 1), (-g, 0, -1), (-g, 0, 1)]

    def unit(p):
        ln = math.sqrt(sum(x * x for x in p))
        return tuple(x / ln for x in p)

    v = [unit(p) for p in base]
    t = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2),
         (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5),
         (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    for _ in range(subdivisions):
        mid = {}

        def midpoint(a, b):
            key = (min(a, b), max(a, b))
            if key not in mid:
                v.append(unit(tuple((v[a][i] + v[b][i]) / 2 for i in range(3))))
                mid[key] = len(v) - 1
            return mid[key]

        nt = []
        for a, b, c in t:
            ab, bc, ca = midpoint(a, b), midpoint(b, c), midpoint(c, a)
            nt += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        t = nt
    return [tuple(r * x for x in p) for p in v], t


def moved(mesh, dx, dy, dz):
    v, t = mesh
    return [(x + dx, y + dy, z + dz) for x, y, z in v], t


def union(*meshes):
    """Disjoint (at most touching) closed parts as one file. Parts never share
    vertex positions, so each stays a closed shell and the volume integrals add."""
    v, t = [], []
    for mv, mt in meshes:
        off = len(v)
        v += mv
        t += [(a + off, b + off, c + off) for a, b, c in mt]
    return v, t


def oru_box():
    # orbital replacement unit: body 0.14 x 0.09 x 0.07 with a grab handle on top
    h = 0.035
    body = box(0.14, 0.09, 0.07)
    post_a = moved(box(0.012, 0.012, 0.03), -0.04, 0, h + 0.015)
    post_b = moved(box(0.012, 0.012, 0.03), 0.04, 0, h + 0.015)
    grip = moved(box(0.10, 0.014, 0.012), 0, 0, h + 0.03 + 0.006)
    return union(body, post_a, post_b, grip)


def t_handle_tool():
    # a T-handle driver: shaft radius 0.008, length 0.16, handle 0.09 x 0.022 x 0.022
    shaft = cylinder(0.008, 0.16, 24)
    handle = moved(box(0.09, 0.022, 0.022), 0, 0, 0.08 + 0.011)
    return union(shaft, handle)


if __name__ == "__main__":
    out = sys.argv[1] if len(sys.argv) > 1 else "models"
    write_stl(out + "/box.stl", *box(0.08, 0.06, 0.04))
    write_stl(out + "/cylinder.stl", *cylinder(0.03, 0.12, 64))
    write_stl(out + "/sphere.stl", *icosphere(0.04, 3))
    write_stl(out + "/oru_box.stl", *oru_box())
    write_stl(out + "/canister.stl", *cylinder(0.04, 0.20, 48))
    write_stl(out + "/t_handle_tool.stl", *t_handle_tool())
