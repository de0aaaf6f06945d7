#!/bin/sh
# The paper dragline on a bed 300 mm longer than the default (1850 mm), so that the 1 m force is clear of the
# bed's end wall (README, "3D dragline", session 13). Run from a directory holding the dragline_3d binary as
# ./dragline_3d.bin (release build of the `dragline_3d` example at the commit named in README.md here).
# Usage: THREADS=n ./run.sh [checkpoint-to-resume]      (output in ./out, log in ./log.txt)
cd "$(dirname "$0")"
T=${THREADS:-1}
if [ -n "$1" ]; then R="--resume $1"; else R=""; fi
exec nice -n 19 /usr/bin/time -v ./dragline_3d.bin --fidelity paper --seed 1 --bed-length-mm 1850 \
  --threads "$T" --out out --checkpoint-every 0.5 $R >> log.txt 2>&1
