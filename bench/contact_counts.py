#!/usr/bin/env python3
"""Instruction and cache-miss counts of the contact solver, for A/B comparisons on a noisy machine.

On a shared VM the wall time of the same binary varies by up to 2x between runs, so a change
of 5-15 % in the contact phases cannot be seen in `bench_step`'s timings. Cachegrind's counts
do not depend on the load: this runs `bench_step` under cachegrind (contact phases only:
gravity every 1000 steps, the collapsed state in a run's index order) for each binary and
scheme, and sums the events of the contact solver's functions, the search apart.

Usage: python3 bench/contact_counts.py [--scheme trapezoid|pkdgrav]... [--n N] [--steps S]
                                       [--mu MU] BENCH_STEP [BENCH_STEP ...]
Needs valgrind (apt-get install valgrind). "L2" is a simulated 1 MB, 16-way level, this
machine's L2 (lscpu); the counts include the warm-up and the output step, the same for
every binary. Results: bench/RESULTS.md ("Contacts: what the trapezoid's passes carry").
"""
import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile

# Functions of integrator/contacts.cpp and the neighbour search (symbol names, no debug info).
SOLVER = re.compile(r"ContactSolver|normal_impulse|friction_energy|rotate|rolling_rate|oscillator_path|"
                    r"recurrence_peak|amplitude_factor|path_entry_factor|tangential_|rolling_moment|"
                    r"twisting_moment|transport_springs|pair_law|trapezoid_|time_since_entry|tunnelling")
SEARCH = re.compile(r"scan_candidates|search_grid|filter_overlapping|find_overlapping|find_pairs")


def events_by_function(path):
    """{function: {event: count}} from a cachegrind output file."""
    names, totals, fn = None, {}, None
    with open(path) as f:
        for line in f:
            if line.startswith("events:"):
                names = line.split()[1:]
            elif line.startswith("fn="):
                fn = line[3:].strip()
            elif fn is not None and line[:1].isdigit():
                counts = totals.setdefault(fn, [0] * len(names))
                for i, v in enumerate(line.split()[1:]):
                    counts[i] += int(v)
    return {fn: dict(zip(names, c)) for fn, c in totals.items()}


def summed(by_fn, keep):
    out = {"Ir": 0, "refs": 0, "L2": 0}
    for fn, e in by_fn.items():
        if keep(fn):
            out["Ir"] += e.get("Ir", 0)
            out["refs"] += e.get("Dr", 0) + e.get("Dw", 0)
            out["L2"] += e.get("DLmr", 0) + e.get("DLmw", 0)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("binaries", nargs="+", help="bench_step binaries to compare")
    ap.add_argument("--scheme", action="append", choices=["trapezoid", "pkdgrav"])
    ap.add_argument("--n", type=float, default=1e5)
    ap.add_argument("--steps", type=int, default=4)
    ap.add_argument("--mu", type=float, default=0.5)
    a = ap.parse_args()
    if not shutil.which("valgrind"):
        sys.exit("contact_counts: valgrind not found (apt-get install valgrind)")
    for b in a.binaries:
        if not os.access(b, os.X_OK):
            sys.exit(f"contact_counts: {b}: not an executable bench_step")
    schemes = a.scheme or ["trapezoid", "pkdgrav"]
    print(f"# contact solver (search apart) and search under cachegrind: N = {a.n:g}, "
          f"{a.steps} steps, mu = {a.mu:g}, collapsed --shuffle, gravity every 1000 steps")
    print(f"{'scheme':10} {'solver Ir':>10} {'refs':>9} {'L2 miss':>9} {'search Ir':>10} {'L2 miss':>9}  binary")
    with tempfile.TemporaryDirectory() as tmp:
        for scheme in schemes:
            for b in a.binaries:
                out = os.path.join(tmp, "cg.out")
                cmd = ["valgrind", "--tool=cachegrind", "--cache-sim=yes", "--LL=1048576,16,64",
                       f"--cachegrind-out-file={out}", b, "--method", "tree", "--threads", "1",
                       "--scheme", scheme, "--state", "collapsed", "--steps", str(a.steps),
                       "--every", "1000", "--mu", str(a.mu), "--shuffle", "--n", f"{a.n:g}"]
                env = dict(os.environ, OMP_NUM_THREADS="1")
                run = subprocess.run(cmd, env=env, capture_output=True, text=True)
                if run.returncode != 0:
                    sys.exit(f"contact_counts: {b} ({scheme}) failed:\n{run.stderr[-2000:]}")
                by_fn = events_by_function(out)
                solver = summed(by_fn, lambda f: SOLVER.search(f) and not SEARCH.search(f))
                search = summed(by_fn, lambda f: SEARCH.search(f))
                print(f"{scheme:10} {solver['Ir'] / 1e6:9.0f}M {solver['refs'] / 1e6:8.0f}M "
                      f"{solver['L2'] / 1e6:8.2f}M {search['Ir'] / 1e6:9.0f}M {search['L2'] / 1e6:8.2f}M  {b}",
                      flush=True)


if __name__ == "__main__":
    main()
