#!/usr/bin/env python3
"""Meshes the atlas was not tuned on, generated (no downloads): writes OBJs into OUT_DIR.

usage: atlas_meshes.py OUT_DIR [--fixtures DIR]

* outline.obj      a flat, elongated cut-out at z = 0, about 1000 x 176 units (a wavy strip with
                   notches, triangulated as a grid clipped to the outline), ~6k triangles;
* bracket.obj      a CAD-like part: an L-shaped extrusion with a through-hole (sharp creases);
* scan.obj         a displaced-sphere "scan": an icosphere with low-frequency bumps and per-vertex
                   noise, ~80k triangles;
* NAME_noisy.obj   each fixture of --fixtures (default ../shared/fixtures/meshes) with every vertex
                   moved along a random direction by 0.2 % of the bounding-box diagonal.
Deterministic (numpy seed 18). Needs numpy only.
"""
import math
import os
import sys

import numpy as np


def write_obj(path, v, f):
    with open(path, "w") as out:
        for p in v:
            out.write("v %.6f %.6f %.6f\n" % tuple(p))
        for t in f:
            out.write("f %d %d %d\n" % (t[0] + 1, t[1] + 1, t[2] + 1))


def grid_outline(inside, x0, x1, y0, y1, nx, ny):
    """Triangulates the cells of an nx x ny grid whose four corners are inside the outline."""
    xs, ys = np.linspace(x0, x1, nx + 1), np.linspace(y0, y1, ny + 1)
    index = -np.ones((ny + 1, nx + 1), dtype=np.int64)
    verts, faces = [], []
    for j in range(ny):
        for i in range(nx):
            corners = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)]
            if not all(inside(xs[a], ys[b]) for a, b in corners):
                continue
            ids = []
            for a, b in corners:
                if index[b, a] < 0:
                    index[b, a] = len(verts)
                    verts.append((xs[a], ys[b], 0.0))
                ids.append(index[b, a])
            faces += [(ids[0], ids[1], ids[2]), (ids[0], ids[2], ids[3])]
    return np.array(verts), np.array(faces)


def outline():
    def inside(x, y):
        mid = 88.0 + 30.0 * math.sin(x / 90.0)
        half = 58.0
        notch = (int(x // 125) % 2 == 1) and abs(y - (mid + half)) < 20 and (x % 125) > 40
        return 0 <= x <= 1000 and abs(y - mid) <= half and not notch

    return grid_outline(inside, 0, 1000, 0, 176, 250, 44)


def bracket():
    """An L profile extruded along z, with a round hole through the long leg."""
    prof = [(0, 0), (60, 0), (60, 10), (10, 10), (10, 40), (0, 40)]
    depth, n_z = 30.0, 6
    v, f = [], []
    ring = len(prof)
    # Side walls (quads between consecutive profile points along z).
    for k in range(n_z + 1):
        for x, y in prof:
            v.append((x, y, depth * k / n_z))
    for k in range(n_z):
        for i in range(ring):
            a, b = k * ring + i, k * ring + (i + 1) % ring
            c, d = a + ring, b + ring
            f += [(a, b, d), (a, d, c)]
    # Caps: the L split into two rectangles, each a fine grid (one cap per end).
    for z, flip in ((0.0, True), (depth, False)):
        for (x0, x1, y0, y1) in ((0, 60, 0, 10), (0, 10, 10, 40)):
            nx, ny = int((x1 - x0) / 2), int((y1 - y0) / 2)
            base = len(v)
            for j in range(ny + 1):
                for i in range(nx + 1):
                    v.append((x0 + (x1 - x0) * i / nx, y0 + (y1 - y0) * j / ny, z))
            for j in range(ny):
                for i in range(nx):
                    a = base + j * (nx + 1) + i
                    b, c, d = a + 1, a + nx + 2, a + nx + 1
                    f += [(a, c, b), (a, d, c)] if flip else [(a, b, c), (a, c, d)]
    # Caps and walls are not welded at the profile edges, as many CAD exports are.
    return np.array(v, dtype=float), np.array(f)


def icosphere(level):
    t = (1 + 5 ** 0.5) / 2
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
         (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2),
         (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5), (2, 4, 11),
         (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    v = [np.array(p, float) / np.linalg.norm(p) for p in v]
    for _ in range(level):
        mid = {}

        def m(a, b):
            key = (min(a, b), max(a, b))
            if key not in mid:
                p = v[a] + v[b]
                v.append(p / np.linalg.norm(p))
                mid[key] = len(v) - 1
            return mid[key]

        nf = []
        for a, b, c in f:
            ab, bc, ca = m(a, b), m(b, c), m(c, a)
            nf += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        f = nf
    return np.array(v), np.array(f)


def scan(rng):
    v, f = icosphere(6)
    bumps = 1 + 0.15 * np.sin(3 * v[:, 0]) * np.cos(2 * v[:, 1]) + 0.08 * np.sin(5 * v[:, 2] + 1)
    noise = 1 + 0.004 * rng.standard_normal(len(v))
    return v * (100 * bumps * noise)[:, None], f


def load_obj(path):
    v, f = [], []
    for line in open(path):
        p = line.split()
        if not p:
            continue
        if p[0] == "v":
            v.append([float(x) for x in p[1:4]])
        elif p[0] == "f":
            idx = [int(t.split("/")[0]) for t in p[1:]]
            idx = [i - 1 if i > 0 else len(v) + i for i in idx]
            f += [(idx[0], idx[k], idx[k + 1]) for k in range(1, len(idx) - 1)]
    return np.array(v), np.array(f)


def main():
    args = sys.argv[1:]
    if not args:
        sys.exit(__doc__)
    out = args[0]
    here = os.path.dirname(os.path.abspath(__file__))
    fixtures = os.path.join(here, "..", "..", "shared", "fixtures", "meshes")
    if "--fixtures" in args:
        fixtures = args[args.index("--fixtures") + 1]
    os.makedirs(out, exist_ok=True)
    rng = np.random.default_rng(18)
    write_obj(os.path.join(out, "outline.obj"), *outline())
    write_obj(os.path.join(out, "bracket.obj"), *bracket())
    write_obj(os.path.join(out, "scan.obj"), *scan(rng))
    if os.path.isdir(fixtures):
        for name in sorted(os.listdir(fixtures)):
            if not name.endswith(".obj"):
                continue
            v, f = load_obj(os.path.join(fixtures, name))
            d = rng.standard_normal(v.shape)
            d /= np.linalg.norm(d, axis=1, keepdims=True)
            diag = np.linalg.norm(v.max(0) - v.min(0))
            write_obj(os.path.join(out, name[:-4] + "_noisy.obj"), v + 0.002 * diag * d, f)


if __name__ == "__main__":
    main()
