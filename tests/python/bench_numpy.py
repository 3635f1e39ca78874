#!/usr/bin/env python3
"""What passing numpy clouds to graspsim costs (the figures of docs/api.md, "Python").

    PYTHONPATH=build/default/python python3 tests/python/bench_numpy.py [POINTS]

For a cloud of POINTS (default 100000) points and normals, float32 and float64: the conversion and
checks plan() does of its arguments alone (graspsim._graspsim._convert_cloud: the rows into the planner's
float32 storage, the finite/zero-normal checks, the far-point check), its median over 21 calls;
plan() itself on the same cloud (top=1) for scale; and numpy's own copy of the arrays for
comparison. Timings on a loaded machine are only good for ratios within one run."""
import statistics
import sys
import time

import numpy as np

import graspsim


def median_seconds(f, repeats=21):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 100_000
    rng = np.random.default_rng(1)
    # points on a 10 cm sphere with outward normals (a cloud plan() accepts)
    normals = rng.normal(size=(n, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    points = 0.05 * normals
    print(f"graspsim {graspsim.__version__}: {n} points + normals")
    for dtype in (np.float32, np.float64):
        p, q = points.astype(dtype), normals.astype(dtype)
        convert = median_seconds(lambda: graspsim._graspsim._convert_cloud(p, q, checks=False))
        checked = median_seconds(lambda: graspsim._graspsim._convert_cloud(p, q))
        copy = median_seconds(lambda: (p.copy(), q.copy()))
        plan = median_seconds(lambda: graspsim.plan(p, q, top=1), repeats=3)
        print(f"  {np.dtype(dtype).name}: conversion {convert * 1e3:.2f} ms, with the checks {checked * 1e3:.2f} ms "
              f"(numpy's own copy of both arrays {copy * 1e3:.2f} ms); plan(top=1) {plan * 1e3:.0f} ms")


if __name__ == "__main__":
    main()
