#!/usr/bin/env bash
# Side-by-side throughput: LAMMPS MACHDYN (TLSPH, the peer) and fvpm on the same problem — a
# 100 µm sphere at 55 m/s normal to a 0.30 × 0.30 × 0.15 mm Ti-6Al-4V plate (Johnson-Cook),
# spacing 5 µm, NSTEPS steps — on 1 and 2 ranks/threads. Prints particle-steps/s, core-µs per
# particle-step and the fvpm/peer ratio, plus the steps each code needs per impact.
# Usage: benches/lammps_side_by_side.sh [NSTEPS]   (installs LAMMPS into .venv-lammps on first use)
set -euo pipefail
cd "$(dirname "$0")/.."
nsteps="${1:-300}"
venv="$PWD/.venv-lammps"
if [ ! -x "$venv/bin/lmp" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q "lammps[mpi]"
fi
cargo build --release --quiet
work="$(mktemp -d)"
cp benches/lammps/in.* "$work/"
cp -r materials "$work/"
# fvpm: the same plate as one 5 µm level, a rigid sphere; the impact is cut after the same number
# of steps by its time-out (Δt = 0.3 Δx/(c_L + v) ≈ 2.42e-10 s).
dt=2.42e-10
cat > "$work/fvpm-plate.toml" <<TOML
[target]
material = "ti-6al-4v"
model = "johnson-cook"
finest_spacing = 5.0e-6
levels = 1
fine_width = 3.0e-4
fine_depth = 1.5e-4
[erodent]
velocity = 55.0
angle_deg = 90.0
friction = 0.0
impacts = 1
start_gap = 1.0e-8
[numerics]
max_impact_time = $(python3 -c "print($nsteps*$dt)")
relaxation_time = 0.0
TOML
printf "%-8s %-6s %12s %14s %16s\n" code ranks particles "p-steps/s" "core-us/p-step"
declare -A rate
for n in 1 2; do
  log="$work/lammps-$n.log"
  (cd "$work" && PATH="$venv/bin:$PATH" mpirun -np "$n" \
      lmp -in in.sphere_plate_tlsph -var dx 0.005 -var nsteps "$nsteps" -var kcontact 1000 -var thermoevery 100 > "$log" 2>&1)
  read -r loop atoms steps < <(python3 - "$log" <<'PY'
import re, sys
t = open(sys.argv[1]).read()
m = re.search(r"Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps with (\d+) atoms", t)
print(m.group(1), m.group(3), m.group(2))
PY
)
  r=$(python3 -c "print($atoms*$steps/$loop)")
  rate[lammps$n]=$r
  printf "%-8s %-6s %12s %14.3e %16.3f\n" lammps "$n" "$atoms" "$r" "$(python3 -c "print($n*1e6/$r)")"
  out="$work/fvpm-$n"
  target/release/fvpm -q run "$work/fvpm-plate.toml" --out "$out" --threads "$n"
  read -r parts fr < <(python3 -c "import json; s=json.load(open('$out/summary.json')); print(s['n_particles'], s['particle_steps_per_s'])")
  rate[fvpm$n]=$fr
  printf "%-8s %-6s %12s %14.3e %16.3f\n" fvpm "$n" "$parts" "$fr" "$(python3 -c "print($n*1e6/$fr)")"
done
for n in 1 2; do
  printf "ratio fvpm/lammps on %s: %.2f\n" "$n" "$(python3 -c "print(${rate[fvpm$n]}/${rate[lammps$n]})")"
done
echo "steps per impact: LAMMPS dt = 0.1·2r/c_p (see benches/lammps/README); fvpm: 'fvpm check' reports them"
