#!/bin/bash
# Paper slab, 45 mm: 500 mm fill, 120 mm deep, seed 1, one thread. Resume: pass a checkpoint as $1.
cd /work/runs/slab_paper
extra=""
if [ -n "$1" ]; then extra="--resume $1"; fi
setsid nohup /usr/bin/time -v ./silo_2d.bin --dim 3 --fidelity paper --opening-mm 45 --threads 2 \
  --checkpoint-every 0.5 --out /work/runs/slab_paper/o45 $extra > run45_$(date +%H%M).log 2> time45_$(date +%H%M).log < /dev/null &
