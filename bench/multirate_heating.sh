#!/usr/bin/env bash
# Does multi-rate stepping heat a collapsing cloud's aggregates? (integrator/GRAVITY.md sec. 8,
# bench/RESULTS.md "Multi-rate stepping"). The Slurm test's collapse (200 particles, the paper's
# cloud mass at 1 AU, k_n = 1e12, 10 steps per collision, tree gravity, frictionless, t_end =
# 2e6 s) is run at k = 1 and at each multi-rate variant below, for 3 seeds, and the energy
# balance of each run's summary line is printed:
#   balance = |d(E + contact elastic + dissipated)| / max(|E0|, dissipated)   (k = 1: ~0.008)
# with the run's wall and gravity seconds (1 thread per run, two runs at a time).
#
#   bench/multirate_heating.sh OUT [CAIRN]     CAIRN defaults to build/release/cli/cairn
set -euo pipefail
out=${1:?usage: bench/multirate_heating.sh OUT [CAIRN]}
cairn=$(realpath "${2:-build/release/cli/cairn}")
mkdir -p "$out"
out=$(realpath "$out")

# name  every_steps  multirate  near_reach  near_taper
variants="k1 1 spread 0 1
impulse-k2 2 impulse 0 1
impulse-k5 5 impulse 0 1
spread-k2 2 spread 0 1
spread-k5 5 spread 0 1
spread-k10 10 spread 0 1
near2.5-k5 5 spread 2.5 1
near3-k2 2 spread 3 1
near3-k5 5 spread 3 1
near3-k10 10 spread 3 1
near3-k20 20 spread 3 1"

jobs=()
while read -r name k scheme reach taper; do
  for seed in 1 2 3; do
    scene="$out/$name-s$seed.toml"
    cat > "$scene" <<EOF
[run]
t_end_s = 2.0e6
dt_s = "auto"
output_every_s = 1.0e6
seed = $seed
[cloud]
n_particles = 200
mass_kg = 4.19e18
particle_density_kg_m3 = 1000.0
a_sun_au = 1.0
radius_over_rhill = 0.3
f_rotation = 0.4
[gravity]
theta = 0.5
every_steps = $k
multirate = "$scheme"
near_reach = $reach
near_taper = $taper
[contacts]
k_n = 1.0e12
eps_n = 0.5
eps_t = 1.0
steps_per_collision = 10
EOF
    jobs+=("$name-s$seed")
  done
done <<< "$variants"

printf '%s\n' "${jobs[@]}" |
  OMP_NUM_THREADS=1 xargs -P 2 -I{} sh -c "rm -rf '$out/{}' && '$cairn' run '$out/{}.toml' --out '$out/{}' > '$out/{}.log' 2>&1"

printf '%-12s %-6s %-10s %-8s %-8s\n' variant seed balance wall_s grav_s
for j in "${jobs[@]}"; do
  log="$out/$j.log"
  balance=$(sed -n 's/.*max(|E0|, dissipated) = \([0-9.e+-]*\).*/\1/p' "$log")
  wall=$(sed -n 's/^wall time \([0-9.e+-]*\) s.*/\1/p' "$log")
  grav=$(sed -n 's/.* gravity \([0-9.e+-]*\),.*/\1/p' "$log")
  printf '%-12s %-6s %-10s %-8s %-8s\n' "${j%-s*}" "${j##*-s}" "${balance:-?}" "${wall:-?}" "${grav:-?}"
done
