#!/usr/bin/env bash
# Interleaved pairs of two bench_settled_bed binaries on the peer bed: in each pair both run once, the order
# alternating, and the pair's ratio B/A of particle-steps per second is kept; prints every pair and the median
# ratio with the number of pairs B won. A host that slows both runs of a pair alike leaves the ratio, so this
# resolves changes of a few per cent where whole sittings do not (BENCHMARKS.md, "Session 19").
# usage: benches/ab_pairs.sh N THREADS PAIRS STEPS BIN_A BIN_B
#   e.g. benches/ab_pairs.sh 5000 1 10 1500 old/bench_settled_bed new/bench_settled_bed
set -euo pipefail
n=$1; t=$2; pairs=$3; steps=$4
a=$(realpath "$5"); b=$(realpath "$6")
cd "$(dirname "$0")/../../shared/peer-bench"
out=$(mktemp -d)
rate() { python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['metrics']['particle_steps_per_s'] / 1e6)" "$1/report.json"; }
ratios=""
for r in $(seq 1 "$pairs"); do
  if [ $((r % 2)) -eq 0 ]; then order="a b"; else order="b a"; fi
  for x in $order; do
    bin=$a; [ "$x" = b ] && bin=$b
    "$bin" --bed "bed_$n.xyzr" --threads "$t" --quiet --warmup 300 --steps "$steps" --out "$out/$x" > /dev/null
  done
  ra=$(rate "$out/a"); rb=$(rate "$out/b")
  printf '%d A=%.2f B=%.2f\n' "$r" "$ra" "$rb"
  ratios="$ratios $(python3 -c "print($rb / $ra)")"
done
rm -rf "$out"
python3 -c "import statistics,sys; v=[float(x) for x in sys.argv[1:]]; print('median ratio B/A', round(statistics.median(v), 4), '; B won', sum(x > 1 for x in v), 'of', len(v))" $ratios
