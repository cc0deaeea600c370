#!/bin/sh
# The most issue 43's item 2 (both gradient shards' row-independent products merged into
# one) could give, measured before building it: `strong-novelty` with one gradient shard
# of 8 sequences (every product of a minibatch at full height: 8-row GRU steps, 256-row
# layers; its sums differ, so this is a bound, not the change) against the recipe's two
# shards of 4, alternated, each round at 1 and 2 threads. Prints env steps/s and the ms
# per update of the shards phase and of the whole update.
#   bench/merged_bound.sh BINARY [ROUNDS] [STEPS]
set -eu
BIN=$1; ROUNDS=${2:-3}; STEPS=${3:-40960}
HERE=$(cd "$(dirname "$0")/.." && pwd)
ONE=$(mktemp /tmp/merged-bound-XXXXXX.toml)
sed 's/^grad_shards = 2$/grad_shards = 1/' "$HERE/recipes/aids/strong-novelty.toml" > "$ONE"
grep -q '^grad_shards = 1$' "$ONE"
for r in $(seq 1 "$ROUNDS"); do
  for t in 1 2; do
    for recipe in strong-novelty "$ONE"; do
      "$BIN" bench train --recipe "$recipe" --scenario b --method re-ppo --steps "$STEPS" --threads "$t" --phases --json 2>/dev/null |
        python3 -c '
import json, sys
d = json.load(sys.stdin)
p = d["phases_ms_per_update"]
name = "2 shards" if sys.argv[1] == "strong-novelty" else "1 shard"
sps, t, sh, tot = d["steps_per_second"], d["threads"], p["learn: shards fwd+bwd"], p["total"]
print(f"round {sys.argv[2]} threads {t} {name}: {sps:.0f} steps/s, shards {sh:.1f} ms, update {tot:.1f} ms")
' "$recipe" "$r"
    done
  done
done
rm -f "$ONE"
