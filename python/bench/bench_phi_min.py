#!/usr/bin/env python3
"""Bench note (not a test): phi_min over a 200 x 200 (beta, gamma) grid at one Omega
through cairn.shapes.phi_min, against a Python loop of scalar calls in the same run.

    PYTHONPATH=build/release/python python3 python/bench/bench_phi_min.py [--n 200] [--omega 0.5] [--repeat 5]

Figures: bench/RESULTS.md "Python".
"""

import argparse
import time

import numpy as np

import cairn


def best_of(repeat, f):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=200)
    ap.add_argument("--omega", type=float, default=0.5)
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()

    # Full square grid (beta > gamma cells are NaN) and an all-valid grid beta = t gamma.
    b, g = np.meshgrid(np.linspace(0, 0.95, a.n), np.linspace(0, 0.95, a.n), indexing="ij")
    t, gg = np.meshgrid(np.linspace(0, 1, a.n), np.linspace(0, 0.95, a.n), indexing="ij")
    bv = t * gg
    t_full, phi_full = best_of(a.repeat, lambda: cairn.shapes.phi_min(b, g, a.omega, invalid="nan"))
    t_valid, phi_valid = best_of(a.repeat, lambda: cairn.shapes.phi_min(bv, gg, a.omega))
    flat_b, flat_g = bv.ravel().tolist(), gg.ravel().tolist()
    t_loop, loop = best_of(1, lambda: [cairn.shapes.phi_min(x, y, a.omega) for x, y in zip(flat_b, flat_g)])
    assert np.array_equal(np.array(loop), phi_valid.ravel(), equal_nan=True)
    n = a.n * a.n
    print(f"grid {a.n} x {a.n} = {n} points, Omega = {a.omega}, best of {a.repeat}")
    print(f"full square grid (beta > gamma -> NaN): {t_full:.4f} s  ({np.isnan(phi_full).sum()} NaN)")
    print(f"all-valid grid (beta = t gamma):        {t_valid:.4f} s  ({t_valid / n * 1e6:.2f} us/point, "
          f"{np.isnan(phi_valid).sum()} unsupported)")
    print(f"Python loop of scalar calls, same grid: {t_loop:.4f} s  (ratio {t_loop / t_valid:.1f}x)")


if __name__ == "__main__":
    main()
