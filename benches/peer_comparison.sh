#!/usr/bin/env bash
# Times bench_settled_bed beside LAMMPS and LIGGGHTS (../shared/peer-bench/run-peer.sh) in one
# sitting and prints a markdown table of million particle-steps per second; the same rows go to a
# CSV table (CSV, default $CARGO_TARGET_DIR/peer_comparison.csv; header
# code,n,threads,particle_steps_per_s,contacts_per_particle), which the bench_plot example plots.
# usage: benches/peer_comparison.sh [SIZES] [WARMUP STEPS] [CSV]
#   e.g. benches/peer_comparison.sh "5000 20000" 1000 5000 peer.csv
set -euo pipefail
cd "$(dirname "$0")/.."
sizes=${1:-"5000 20000 80000"}; warm=${2:-1000}; steps=${3:-5000}
csv=${4:-${CARGO_TARGET_DIR:-target}/peer_comparison.csv}
mkdir -p "$(dirname "$csv")"
{ echo "# benches/peer_comparison.sh \"$sizes\" $warm $steps, $(date -u '+%Y-%m-%d %H:%M UTC'), $(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
  echo "code,n,threads,particle_steps_per_s,contacts_per_particle"; } > "$csv.tmp"
peer=../shared/peer-bench/run-peer.sh
cargo build --release -q -p dem-experiments --example bench_settled_bed
bin=${CARGO_TARGET_DIR:-target}/release/examples/bench_settled_bed
out=$(mktemp -d)
printf '| code | N | threads/ranks | M particle-steps/s | contacts per particle |\n| --- | --- | --- | --- | --- |\n'
for n in $sizes; do
  for t in 1 2; do
    $bin --bed "bed_$n.xyzr" --threads $t --quiet --warmup "$warm" --steps "$steps" --out "$out/ours_${n}_$t" >/dev/null
    python3 - "$out/ours_${n}_$t/report.json" "$n" "$t" "$csv.tmp" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))["metrics"]
print(f"| dem (this) | {sys.argv[2]} | {sys.argv[3]} | {r['particle_steps_per_s']/1e6:.2f} | {r['contacts_per_particle']:.3f} |")
with open(sys.argv[4], "a") as f:
    f.write(f"dem,{sys.argv[2]},{sys.argv[3]},{r['particle_steps_per_s']!r},{r['contacts_per_particle']!r}\n")
PY
    for code in lammps liggghts; do
      line=$(bash "$peer" $code "$n" $t "$warm" "$steps")
      python3 - "$line" "$csv.tmp" <<'PY'
import sys
kv = dict(x.split('=', 1) for x in sys.argv[1].split())
print(f"| {kv['peer']} | {kv['N']} | {kv['ranks']} | {float(kv['particle_steps_per_s'])/1e6:.2f} | {float(kv['contacts_per_particle']):.3f} |")
with open(sys.argv[2], "a") as f:
    f.write(f"{kv['peer']},{kv['N']},{kv['ranks']},{float(kv['particle_steps_per_s'])!r},{float(kv['contacts_per_particle'])!r}\n")
PY
    done
  done
done
rm -rf "$out"
mv "$csv.tmp" "$csv"
echo "csv: $csv" >&2
