#!/usr/bin/env bash
# Interleaved repeats of bench_settled_bed and LAMMPS (../shared/peer-bench/run-peer.sh) in one sitting:
# for each size and repeat, ours on 1 thread, LAMMPS on 1 rank, ours on 2 threads, LAMMPS on 2 ranks, so
# that a slow spell of the machine hits both codes alike. Prints one CSV row per run (header
# code,n,threads,repeat,particle_steps_per_s) to CSV and the medians as a markdown table on stdout; every run
# also goes to CSV's stem + .throughput.csv in the table format of benches/peer_comparison.sh (header
# code,n,threads,particle_steps_per_s,contacts_per_particle), which the bench_plot example plots (medians).
# usage: [PEERS="lammps liggghts"] benches/peer_repeats.sh [SIZES] [REPEATS] [WARMUP STEPS] [CSV] [BIN]
#   e.g. benches/peer_repeats.sh "5000 20000 80000" 3 500 3000 repeats.csv
# BIN: a bench_settled_bed binary (default: built here, release). PEERS: the peers timed after ours in each
# repeat (default lammps, which must be among them: the ratio columns are against LAMMPS; the others get median
# columns of their own).
set -euo pipefail
cd "$(dirname "$0")/.."
sizes=${1:-"5000 20000 80000"}; reps=${2:-3}; warm=${3:-500}; steps=${4:-3000}
csv=${5:-${CARGO_TARGET_DIR:-target}/peer_repeats.csv}
bin=${6:-}
peers=${PEERS:-lammps}
plot_csv=${csv%.csv}.throughput.csv
if [ -z "$bin" ]; then
  cargo build --release -q -p dem-experiments --example bench_settled_bed
  bin=${CARGO_TARGET_DIR:-target}/release/examples/bench_settled_bed
fi
bin=$(realpath "$bin") # ours runs from the peer-bench directory
peer=../shared/peer-bench/run-peer.sh
out=$(mktemp -d)
mkdir -p "$(dirname "$csv")"
{ echo "# benches/peer_repeats.sh \"$sizes\" $reps $warm $steps, $(date -u '+%Y-%m-%d %H:%M UTC'), $(git rev-parse --short HEAD 2>/dev/null || echo unknown), bin md5 $(md5sum "$bin" | cut -c1-8)"
  echo "code,n,threads,repeat,particle_steps_per_s"; } > "$csv.tmp"
{ head -n 1 "$csv.tmp"; echo "code,n,threads,particle_steps_per_s,contacts_per_particle"; } > "$plot_csv.tmp"
for n in $sizes; do
  for r in $(seq 1 "$reps"); do
    for t in 1 2; do
      # ours, from the peer-bench directory (the bed files are there)
      (cd ../shared/peer-bench && "$bin" --bed "bed_$n.xyzr" --threads $t --quiet --warmup "$warm" \
        --steps "$steps" --out "$out/ours") > /dev/null
      python3 -c "import json,sys; m=json.load(open(sys.argv[1]))['metrics']; print(f\"dem,$n,$t,$r,{m['particle_steps_per_s']:.5g}\"); print(f\"dem,$n,$t,{m['particle_steps_per_s']!r},{m['contacts_per_particle']!r}\", file=open(sys.argv[2], 'a'))" \
        "$out/ours/report.json" "$plot_csv.tmp" >> "$csv.tmp"
      for code in $peers; do
        line=$(bash "$peer" "$code" "$n" $t "$warm" "$steps")
        python3 -c "import sys; kv=dict(x.split('=',1) for x in sys.argv[1].split()); print(f\"$code,$n,$t,$r,{float(kv['particle_steps_per_s']):.5g}\"); print(f\"$code,$n,$t,{float(kv['particle_steps_per_s'])!r},{float(kv['contacts_per_particle'])!r}\", file=open(sys.argv[2], 'a'))" \
          "$line" "$plot_csv.tmp" >> "$csv.tmp"
      done
    done
  done
done
rm -rf "$out"
mv "$csv.tmp" "$csv"
mv "$plot_csv.tmp" "$plot_csv"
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
others = sorted({k[2] for k in rows} - {'dem', 'lammps'})
for c in others:
    print(f'\n| N | {c} 1 rank | ours / {c} | {c} 2 ranks | ours / {c} |')
    print('| --- | --- | --- | --- | --- |')
    for n in sorted({k[0] for k in rows}):
        med = {(t, x): statistics.median(rows[(n, t, x)]) for t in (1, 2) for x in ('dem', c)}
        rep = {t: ', '.join(f'{v:.2f}' for v in rows[(n, t, c)]) for t in (1, 2)}
        print(f"| {n} | {med[(1, c)]:.2f} ({rep[1]}) | {med[(1, 'dem')] / med[(1, c)]:.2f}x | "
              f"{med[(2, c)]:.2f} ({rep[2]}) | {med[(2, 'dem')] / med[(2, c)]:.2f}x |")
PY
echo "csv: $csv (plot table: $plot_csv)" >&2
