#!/usr/bin/env bash
# Issue 21's controlled experiments on the f = 0.8 cloud (bench/RESULTS.md "Science check"):
# one factor at a time against the baseline N = 1000, a_sun = 0.2 AU, 5 t_ff, 3 seeds.
#
#   bench/science_experiments.sh OUT [STEP...]
#
# STEP (default: all, in this order):
#   base    a_sun = 0.2 AU, N = 1000, 5 t_ff: the baseline (seeds 4-6, = ladder's sN-N1000)
#   asun1   a_sun = 1 AU, N = 1000, 5 t_ff              (seeds 4-6)
#   asun05  a_sun = 0.5 AU, N = 1000, 5 t_ff            (seeds 4-6)
#   len20   a_sun = 0.2 AU, N = 1000, 20 t_ff; also analysed at 5 and 10 t_ff (seeds 4-6)
#   ladderN data/suites/ladder.toml's N group as shipped: N = 500, 1000, 2000, 4000 (seeds 1-12);
#           skipped when OUT/ladder/runs already holds them (e.g. a symlink to a whole ladder run)
#   analysis  persistence K = 1 / 5 (default 3) and planetesimal threshold 5 / 20 particles (default 10)
#             on every finished run (analysis only, catalogue-K1/, catalogue-K5/, catalogue-n5/, catalogue-n20/)
#   summary   bench/science_summary.py OUT > OUT/summary.md
#   truncate:POINT:T_MAX_S:LABEL  OUT/POINT-LABEL: POINT's runs cut at T_MAX_S and analysed
#
# Every point is the ladder's base (data/suites/ladder.toml: the stiffness rule of
# core/resolution.hpp, [cloud] scale_contacts_with_n) with one change. Seeds 4-6 are the
# ladder's N = 1000 seeds, so a point at N = 1000 starts from the same cloud as sN-N1000.
# Stiffness: the shipped ladder's reference_k_n = 5.03e11 at 0.2 AU (max_overlap = 0.2 at the
# 90 m/s impacts measured there; issue 21). a_sun: the free-fall time goes as a_sun^(3/2)
# (t_ff = 1.50e6 s at 1 AU, paper.toml), and the infall speeds as a_sun^(-1/2), so
# reference_k_n is scaled as 1 / a_sun to keep the same fractional overlaps as at 0.2 AU
# (x_max / r ~ v / sqrt(k_n); 1.006e11 at 1 AU, the paper's k_n); then dt ~ sqrt(a_sun) and
# the step count of a run of 5 t_ff goes as a_sun.
# Runs with nice, OMP_NUM_THREADS=1, one run at a time per step (--jobs 1); run two STEPs in
# two shells to use two cores. Cost measured on the 2-core machine: see bench/RESULTS.md.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cairn="${CAIRN:-$here/build/release/cli/cairn}"
out="${1:?usage: bench/science_experiments.sh OUT [STEP...]}"
shift
steps=("$@")
[ ${#steps[@]} -eq 0 ] && steps=(base asun1 asun05 len20 ladderN analysis summary)
mkdir -p "$out"
export OMP_NUM_THREADS=1

# point NAME A_SUN_AU REFERENCE_K_N T_END_S OUTPUT_EVERY_S: one suite file of 3 runs.
point() {
  local name=$1 a=$2 kref=$3 t_end=$4 every=$5
  cat > "$out/$name.toml" <<EOF
# bench/science_experiments.sh: the ladder's f = 0.8 base with a_sun = $a AU.
name = "$name"
description = "science check: f = 0.8, N = 1000, a_sun = $a AU, t_end = $t_end s"
seed_base = 4

[base.run]
t_end_s = $t_end
dt_s = "auto"
output_every_s = $every

[base.cloud]
n_particles = 1000
mass_kg = 4.19e18
particle_density_kg_m3 = 1000.0
a_sun_au = $a
radius_over_rhill = 0.6
f_rotation = 0.8
scale_contacts_with_n = true
reference_k_n = $kref

[base.gravity]
theta = 0.5

[base.contacts]
eps_n = 0.5
eps_t = 1.0
mu_s = 0.0
mu_r = 0.0
mu_t = 0.0
beta = 0.5
steps_per_collision = 10

[base.tides]
enabled = false

[[group]]
suite = "x"
runs_per_point = 3
EOF
  nice "$cairn" suite "$out/$name.toml" --out "$out/$name" --jobs 1 --no-report
}

# truncate NAME T_MAX_S: a copy of every run of NAME holding the snapshots up to T_MAX_S,
# analysed as if the run had stopped there (the same trajectory: the step does not depend on t_end).
truncate_runs() {
  local name=$1 tmax=$2 label=$3
  for run in "$out/$name/runs"/*/; do
    local r dst
    r=$(basename "$run")
    dst="$out/$name-$label/runs/$r"
    rm -rf "$dst"
    mkdir -p "$dst"
    cp "$run/scene.toml" "$dst/"
    for s in "$run"/snap_*.h5; do
      t=$("$cairn" inspect "$s" --json | python3 -c 'import json, sys; print(json.load(sys.stdin)["time_s"])')
      if [ -n "$t" ] && awk -v t="$t" -v m="$tmax" 'BEGIN {exit !(t <= m * 1.0001)}'; then ln -s "$(realpath "$s")" "$dst/"; fi
    done
    awk -F, -v m="$tmax" 'NR == 1 || $1 <= m * 1.0001' "$run/diagnostics.csv" > "$dst/diagnostics.csv"
    nice "$cairn" analyze "$dst" > /dev/null
  done
}

for step in "${steps[@]}"; do
  case $step in
    base) point base 0.2 5.03e11 6.7e5 1.34e5 ;;
    asun1) point asun1 1.0 1.006e11 7.50e6 1.50e6 ;;
    asun05) point asun05 0.5 2.012e11 2.65e6 5.30e5 ;;
    len20)
      point len20 0.2 5.03e11 2.684e6 1.342e5
      truncate_runs len20 6.71e5 t5
      truncate_runs len20 1.342e6 t10 ;;
    ladderN)
      if ls "$out"/ladder/runs/sN-N4000-r03 > /dev/null 2>&1; then continue; fi
      nice "$cairn" suite "$here/data/suites/ladder.toml" --out "$out/ladder" --jobs 1 --no-report \
        $(for n in 500 1000 2000 4000; do for r in 01 02 03; do echo --only sN-N$n-r$r; done; done) ;;
    analysis)
      for run in "$out"/*/runs/*/; do
        [ -f "$run/catalogue/summary.csv" ] || continue
        for k in 1 5; do
          nice "$cairn" analyze "$run" --persistence $k --out "$run/catalogue-K$k" > /dev/null
        done
        for n in 5 20; do
          nice "$cairn" analyze "$run" --min-particles $n --out "$run/catalogue-n$n" > /dev/null
        done
      done ;;
    truncate:*:*:*)  # truncate:POINT:T_MAX_S:LABEL, e.g. truncate:base:4.02e5:t3 (OUT/base-t3)
      IFS=: read -r _ name tmax label <<< "$step"
      truncate_runs "$name" "$tmax" "$label" ;;
    summary) python3 "$here/bench/science_summary.py" "$out" > "$out/summary.md" ;;
    *) echo "unknown step $step" >&2; exit 2 ;;
  esac
done
