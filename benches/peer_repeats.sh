#!/usr/bin/env bash
# Interleaved repeats of bench_settled_bed and LAMMPS (../shared/peer-bench/run-peer.sh) in one sitting:
# for each size and repeat, ours on 1 thread, LAMMPS on 1 rank, ours on 2 threads, LAMMPS on 2 ranks, so
# that a slow spell of the machine hits both codes alike. Prints one CSV row per run (header
# code,n,threads,repeat,particle_steps_per_s) to CSV and the medians as a markdown table on stdout.
# usage: benches/peer_repeats.sh [SIZES] [REPEATS] [WARMUP STEPS] [CSV] [BIN]
#   e.g. benches/peer_repeats.sh "5000 20000 80000" 3 500 3000 repeats.csv
# BIN: a bench_settled_bed binary (default: built here, release).
set -euo pipefail
cd "$(dirname "$0")/.."
sizes=${1:-"5000 20000 80000"}; reps=${2:-3}; warm=${3:-500}; steps=${4:-3000}
csv=${5:-${CARGO_TARGET_DIR:-target}/peer_repeats.csv}
bin=${6:-}
if [ -z "$bin" ]; then
  cargo build --release -q -p dem-experiments --example bench_settled_bed
  bin=${CARGO_TARGET_DIR:-target}/release/examples/bench_settled_bed
fi
peer=../shared/peer-bench/run-peer.sh
out=$(mktemp -d)
mkdir -p "$(dirname "$csv")"
{ echo "# benches/peer_repeats.sh \"$sizes\" $reps $warm $steps, $(date -u '+%Y-%m-%d %H:%M UTC'), $(git rev-parse --short HEAD 2>/dev/null || echo unknown), bin md5 $(md5sum "$bin" | cut -c1-8)"
  echo "code,n,threads,repeat,particle_steps_per_s"; } > "$csv.tmp"
for n in $sizes; do
  for r in $(seq 1 "$reps"); do
    for t in 1 2; do
      # ours, from the peer-bench directory (the bed files are there)
      (cd ../shared/peer-bench && "$bin" --bed "bed_$n.xyzr" --threads $t --quiet --warmup "$warm" \
        --steps "$steps" --out "$out/ours") > /dev/null
      python3 -c "import json,sys; m=json.load(open(sys.argv[1]))['metrics']; print(f\"dem,$n,$t,$r,{m['particle_steps_per_s']:.5g}\")" \
        "$out/ours/report.json" >> "$csv.tmp"
      line=$(bash "$peer" lammps "$n" $t "$warm" "$steps")
      python3 -c "import sys; kv=dict(x.split('=',1) for x in sys.argv[1].split()); print(f\"lammps,$n,$t,$r,{float(kv['particle_steps_per_s']):.5g}\")" \
        "$line" >> "$csv.tmp"
    done
  done
done
rm -rf "$out"
mv "$csv.tmp" "$csv"
python3 - "$csv" <<'PY'
import sys, statistics, collections
rows = collections.defaultdict(list)
for line in open(sys.argv[1]):
    if line.startswith('#') or line.startswith('code'):
        continue
    code, n, t, r, v = line.strip().split(',')
    rows[(int(n), int(t), code)].append(float(v) / 1e6)
print('| N | ours 1 thread | LAMMPS 1 rank | ratio | ours 2 threads | LAMMPS 2 ranks | ratio | ours 2t / 1t |')
print('| --- | --- | --- | --- | --- | --- | --- | --- |')
for n in sorted({k[0] for k in rows}):
    med = {(t, c): statistics.median(rows[(n, t, c)]) for t in (1, 2) for c in ('dem', 'lammps')}
    rep = {(t, c): ', '.join(f'{v:.2f}' for v in rows[(n, t, c)]) for t in (1, 2) for c in ('dem', 'lammps')}
    cell = lambda t, c: f'{med[(t, c)]:.2f} ({rep[(t, c)]})'
    print(f"| {n} | {cell(1, 'dem')} | {cell(1, 'lammps')} | {med[(1, 'dem')] / med[(1, 'lammps')]:.2f}x | "
          f"{cell(2, 'dem')} | {cell(2, 'lammps')} | {med[(2, 'dem')] / med[(2, 'lammps')]:.2f}x | "
          f"{med[(2, 'dem')] / med[(1, 'dem')]:.2f} |")
PY
echo "csv: $csv" >&2
