#!/usr/bin/python3
"""Writes the sphere fixtures of tests/metrics (ASCII PLY, committed; this script documents
how they were made): a unit icosphere (subdivided 4 times, 2562 vertices) as ground truth, and
a "reconstruction" of it: a UV sphere of a different tessellation with radial noise
(sigma 1 cm, seeded) and a few outliers 10-20 cm off, plus one zero-area triangle.
Usage: make_sphere_fixtures.py OUTDIR"""
import sys
import numpy as np


def icosphere(levels):
    t = (1 + 5 ** 0.5) / 2
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t),
         (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
         (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
         (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    v = [np.array(p, float) / np.linalg.norm(p) for p in v]
    for _ in range(levels):
        cache, nf = {}, []
        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in cache:
                m = v[a] + v[b]
                v.append(m / np.linalg.norm(m))
                cache[key] = len(v) - 1
            return cache[key]
        for a, b, c in f:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            nf += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        f = nf
    return np.array(v), f


def uv_sphere(n_lat, n_lon):
    v = [(0, 0, 1)]
    for i in range(1, n_lat):
        th = np.pi * i / n_lat
        for j in range(n_lon):
            ph = 2 * np.pi * j / n_lon
            v.append((np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)))
    v.append((0, 0, -1))
    f = []
    ring = lambda i, j: 1 + (i - 1) * n_lon + (j % n_lon)
    for j in range(n_lon):
        f.append((0, ring(1, j), ring(1, j + 1)))
    for i in range(1, n_lat - 1):
        for j in range(n_lon):
            f.append((ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)))
            f.append((ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)))
    last = len(v) - 1
    for j in range(n_lon):
        f.append((last, ring(n_lat - 1, j + 1), ring(n_lat - 1, j)))
    return np.array(v, float), f


def write(path, v, f):
    with open(path, "w") as out:
        out.write("ply\nformat ascii 1.0\nelement vertex %d\n" % len(v))
        out.write("property float x\nproperty float y\nproperty float z\n")
        out.write("element face %d\nproperty list uchar int vertex_indices\nend_header\n" % len(f))
        for p in v.astype(np.float32):
            out.write("%.9g %.9g %.9g\n" % tuple(float(x) for x in p))
        for t in f:
            out.write("3 %d %d %d\n" % t)


def main():
    out = sys.argv[1]
    rng = np.random.default_rng(20230529)
    gv, gf = icosphere(4)
    write(out + "/sphere_gt.ply", gv, gf)
    rv, rf = uv_sphere(36, 72)
    r = 1 + rng.normal(0, 0.01, len(rv))
    outliers = rng.choice(len(rv), 20, replace=False)
    r[outliers] += rng.uniform(0.1, 0.2, 20) * rng.choice([-1, 1], 20)
    rv = rv * r[:, None] + np.array([0.0, 0.0, 0.003])
    rf.append((5, 5, 6))  # zero area
    write(out + "/sphere_recon.ply", rv, rf)


main()
