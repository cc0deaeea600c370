#!/usr/bin/env bash
# The guide observation's cost (docs/ENVIRONMENT.md, section 15; BENCHMARKS.md): env steps/s
# with and without `[guide]` in random flight, the frontier pilot's evaluation time (OLD
# against NEW, when OLD is given: the planner's searches moved to flat arrays), and
# training on the nine-world mixture with and without the guide. Run on a quiet machine.
#
#   bash bench/guide_speed.sh NEW [OLD]
set -euo pipefail
new="$1"
old="${2:-}"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
for s in b maze forest city; do
    printf 'scenario = "%s"\n[guide]\n' "$s" > "$tmp/$s-guide.toml"
    plain=$("$new" env bench --scenario "$s" --threads 1 --envs 16 --seconds 3 --json | python3 -c 'import json,sys; print(round(json.load(sys.stdin)["steps_per_second"]))')
    guided=$("$new" env bench --config "$tmp/$s-guide.toml" --threads 1 --envs 16 --seconds 3 --json | python3 -c 'import json,sys; print(round(json.load(sys.stdin)["steps_per_second"]))')
    echo "env $s: plain $plain steps/s, guide $guided steps/s"
done
if [ -n "$old" ]; then
    for s in maze forest city; do
        for b in "$old" "$new"; do
            start=$(date +%s.%N)
            "$b" eval --policy frontier --scenario "$s" --episodes 100 --out "$tmp/f.json" > /dev/null 2>&1
            echo "frontier eval $s, $(basename "$b"): $(python3 -c "print(round($(date +%s.%N) - $start, 2))") s"
        done
    done
fi
cd "$root"
python3 - "$tmp" <<'PY'
import sys
sys.path.insert(0, ".")
from bench.generalist import generalist as v1
from bench.generalist import guided
t = v1.mixture_text(None)
open(f"{sys.argv[1]}/plain.toml", "w").write(t)
open(f"{sys.argv[1]}/guided.toml", "w").write(guided.with_guide(t, "guided"))
open(f"{sys.argv[1]}/follow.toml", "w").write(guided.with_guide(t, "follow"))
PY
for m in plain guided follow; do
    start=$(date +%s.%N)
    "$new" train --recipe strong-novelty-ppo --method drpar-ppo --worlds "$tmp/$m.toml" --steps 300000 \
        --threads 1 --out "$tmp/run-$m" --eval-episodes 10 --quiet > /dev/null 2>&1
    echo "train 300k steps on the mixture, $m: $(python3 -c "print(round($(date +%s.%N) - $start, 1))") s"
done
