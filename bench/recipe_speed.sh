#!/bin/sh
# Env steps/s of training under a recipe, two binaries alternated (BENCHMARKS.md, issue 43).
#   bench/recipe_speed.sh OLD_BINARY NEW_BINARY [ROUNDS] [RECIPE] [SCENARIO]
# Each round runs `reppo bench train --recipe R --scenario S --steps 81920 --threads T --json`
# for T = 1, 2 with each binary in turn. The recipe's own method and network: `--method`
# resolves differently across versions (BENCHMARKS.md 2026-12-25 evening).
set -eu
OLD=$1; NEW=$2; ROUNDS=${3:-3}; RECIPE=${4:-strong-novelty}; SCENARIO=${5:-b}
for r in $(seq 1 "$ROUNDS"); do
  for t in 1 2; do
    for b in "$OLD" "$NEW"; do
      s=$("$b" bench train --recipe "$RECIPE" --scenario "$SCENARIO" --steps 81920 --threads "$t" --json 2>/dev/null \
        | python3 -c 'import json,sys; print(round(json.load(sys.stdin)["steps_per_second"]))')
      echo "round $r threads $t $(basename "$b") $s"
    done
  done
done
