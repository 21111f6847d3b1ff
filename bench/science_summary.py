#!/usr/bin/env python3
"""Tables of bench/science_experiments.sh (issue 21): per experiment point, the binaries'
a/R_Hill distribution (the paper's classes of stats/statistics.hpp: ultra-tight < 0.03 <= tight
< 0.05 <= wide < 0.07 <= ultra-wide), the peak overlaps and the shape classes.

    python3 bench/science_summary.py OUT > OUT/summary.md

Reads OUT/<point>/runs/<run>/catalogue*/ (binaries.csv, aggregates.csv) and diagnostics.csv.
Binaries as the report counts them (stats/report_common.cpp true_binaries): not bouncing, both
members with >= the planetesimal threshold of particles; shapes of bodies of >= 50 particles.
"""
import csv
import glob
import math
import os
import re
import statistics
import sys

BOUNDS = [("ultra-tight", 0.0, 0.03), ("tight", 0.03, 0.05), ("wide", 0.05, 0.07), ("ultra-wide", 0.07, math.inf)]
SHAPES = ["spherical", "oblate", "egg-shaped", "prolate", "top-shaped", "flattened"]


def rows(path):
    if not os.path.exists(path):
        return None
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def run_stats(run_dir, catalogue, min_particles):
    aggs = rows(os.path.join(run_dir, catalogue, "aggregates.csv"))
    bins = rows(os.path.join(run_dir, catalogue, "binaries.csv"))
    if aggs is None or bins is None:
        return None
    n_of = {a["aggregate_id"]: int(a["n_particles"]) for a in aggs}
    ok = lambda i: i not in n_of or n_of[i] >= min_particles
    binaries = [b for b in bins if b["bouncing"] == "0" and ok(b["primary_id"]) and ok(b["secondary_id"])]
    a_over = [float(b["a_over_RHill"]) for b in binaries]
    mm = max(binaries, key=lambda b: float(b["m1_kg"]) + float(b["m2_kg"]), default=None)
    shapes = [a["shape_class"] for a in aggs if int(a["n_particles"]) >= 50 and a["shape_class"]]
    n_planetesimals = sum(1 for a in aggs if int(a["n_particles"]) >= min_particles)
    largest = max((float(a["mass_fraction"]) for a in aggs), default=0.0)
    peak = 0.0
    diag = rows(os.path.join(run_dir, "diagnostics.csv"))
    if diag:
        # The running maximum between rows (every step's worst pair) where the run wrote it.
        column = "running_max_overlap_fraction" if "running_max_overlap_fraction" in diag[0] else "max_overlap_fraction"
        peak = max(float(d[column]) for d in diag)
    return dict(floor=contact_floor(run_dir), a=a_over, mm=float(mm["a_over_RHill"]) if mm else None, shapes=shapes, n_p=n_planetesimals,
                n_b=len({b["system_id"] for b in binaries}), largest=largest, peak=peak)


def contact_floor(run_dir):
    """a/R_Hill of two equal touching solid members (stats/report_comparability.cpp):
    2 (9 M_sun / (8 pi rho_p))^(1/3) / a_sun, independent of their mass."""
    a_sun, rho = 1.0, 1000.0
    with open(os.path.join(run_dir, "scene.toml")) as f:
        for line in f:
            key, _, value = line.partition("=")
            if key.strip() == "a_sun_au":
                a_sun = float(value)
            elif key.strip() == "particle_density_kg_m3":
                rho = float(value)
    return 2.0 * (9.0 * 1.98847e30 / (8.0 * math.pi * rho)) ** (1.0 / 3.0) / (a_sun * 1.495978707e11)


def fmt(v, d=3):
    return "–" if v is None else f"{v:.{d}f}"


def point_table(out, catalogue, min_particles):
    lines = ["| point | runs | contact floor a/R_H | N_p / run | binaries / run | a/R_H min | a/R_H median | ultra-tight | tight | wide | "
             "ultra-wide | mm ultra-wide | largest M/M_cloud | peak overlap (max over runs) | shapes (≥ 50 particles) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    groups = {}
    for point in sorted(glob.glob(os.path.join(out, "*", "runs"))):
        name = os.path.basename(os.path.dirname(point))
        for run in sorted(glob.glob(os.path.join(point, "*"))):
            s = run_stats(run, catalogue, min_particles)
            if s is None:
                continue
            # OUT/<point>-partK[-label]/ holds more seeds of <point>[-label] run in another shell.
            key = re.sub(r"-part\d+", "", name)
            if key == "ladder":
                key += ":" + os.path.basename(run).rsplit("-", 1)[0]
            groups.setdefault(key, []).append(s)
    if True:
        for key, ss in sorted(groups.items()):
            a = [x for s in ss for x in s["a"]]
            mm = [s["mm"] for s in ss if s["mm"] is not None]
            counts = [sum(1 for x in a if lo <= x < hi) for _, lo, hi in BOUNDS]
            shapes = {}
            for s in ss:
                for c in s["shapes"]:
                    shapes[c] = shapes.get(c, 0) + 1
            n_shapes = sum(shapes.values())
            shape_text = ", ".join(f"{c} {shapes[c]}" for c in SHAPES if c in shapes) + f" (of {n_shapes})"
            lines.append("| " + " | ".join([
                key, str(len(ss)), fmt(ss[0]["floor"]), fmt(statistics.mean(s["n_p"] for s in ss), 1),
                fmt(statistics.mean(s["n_b"] for s in ss), 1), fmt(min(a) if a else None),
                fmt(statistics.median(a) if a else None)] + [f"{k}/{len(a)}" for k in counts] + [
                f"{sum(1 for x in mm if x >= 0.07)}/{len(mm)}",
                fmt(statistics.mean(s["largest"] for s in ss)),
                fmt(max(s["peak"] for s in ss)) + " (median " + fmt(statistics.median(s["peak"] for s in ss)) + ")",
                shape_text]) + " |")
    return "\n".join(lines)


def main():
    out = sys.argv[1]
    print("# Science check: experiment tables\n")
    for title, catalogue, n in [("default analysis (persistence K = 3, planetesimal >= 10 particles)", "catalogue", 10),
                                ("persistence K = 1 (single snapshot)", "catalogue-K1", 10),
                                ("persistence K = 5", "catalogue-K5", 10),
                                ("planetesimal >= 5 particles", "catalogue-n5", 5),
                                ("planetesimal >= 20 particles", "catalogue-n20", 20)]:
        print(f"## {title}\n")
        print(point_table(out, catalogue, n))
        print()


if __name__ == "__main__":
    main()
