#!/usr/bin/env python3
"""Read a snapshot, find its aggregates and plot their shapes on the (beta, gamma) plane
over contours of the least friction angle phi_min that holds a cohesionless ellipsoid.

    PYTHONPATH=build/release/python python3 examples/beta_gamma.py runs/small/snap_000100.h5 beta_gamma.png

Prints one line per planetesimal (aggregate with >= --min-particles spheres).
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import cairn  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("snapshot", help="snapshot file (any format cairn convert reads)")
    ap.add_argument("out", help="picture to write (.png, .pdf, ...)")
    ap.add_argument("--min-particles", type=int, default=10)
    ap.add_argument("--omega", type=float, default=0.3, help="scaled spin of the phi_min contours")
    args = ap.parse_args()

    snap = cairn.read(args.snapshot)
    agg = cairn.aggregates(snap, min_particles=args.min_particles)
    beta, gamma = [], []
    for k, members in enumerate(agg["members"]):
        if len(members) < args.min_particles:
            continue
        e = cairn.shapes.ellipsoid(snap.position_m[members], snap.mass_kg[members], snap.radius_m[members])
        beta.append(e["beta"])
        gamma.append(e["gamma"])
        print(f"aggregate {k}: {len(members)} particles, beta = {e['beta']!r}, gamma = {e['gamma']!r}")

    # phi_min over the (beta, gamma) plane at one Omega; NaN where beta > gamma or no state holds.
    b, g = np.meshgrid(np.linspace(0, 0.95, 200), np.linspace(0, 0.95, 200), indexing="ij")
    phi = cairn.shapes.phi_min(b, g, args.omega, invalid="nan")
    fig, ax = plt.subplots(figsize=(5, 4.5))
    cs = ax.contourf(b, g, phi, levels=np.arange(0, 50, 5), cmap="Greys")
    fig.colorbar(cs, ax=ax, label=f"phi_min (deg) at Omega = {args.omega}")
    ax.scatter(beta, gamma, c="tab:red", s=20, label=f"{len(beta)} aggregates")
    ax.set_xlabel("beta = 1 - b/a")
    ax.set_ylabel("gamma = 1 - c/a")
    ax.legend(loc="upper left")
    fig.savefig(args.out, dpi=100)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
