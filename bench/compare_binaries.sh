#!/usr/bin/env bash
# Compares two builds of `reppo` on the figures of BENCHMARKS.md, interleaving them so
# that the machine's noise hits both alike. Usage:
#   bench/compare_binaries.sh OLD_BINARY NEW_BINARY [REPS]
# Prints one line per measurement: what, binary, value. "busy" rows run with one other
# CPU-bound process on the machine (a shell busy loop), as users' machines often are.
set -euo pipefail
old="$1"; new="$2"; reps="${3:-3}"
busy() { (while :; do :; done) >/dev/null 2>&1 & echo $!; }
env_bench() { "$1" env bench --scenario "$2" --envs 64 --threads "$3" --seconds 3 --json | python3 -c 'import json,sys; print(round(json.load(sys.stdin)["steps_per_second"]))'; }
train_bench() { "$1" bench train --scenario a --steps 20480 --threads "$3" --method "$2" --json | python3 -c 'import json,sys; print(round(json.load(sys.stdin)["steps_per_second"]))'; }
for r in $(seq "$reps"); do
  for s in a b city; do for t in 1 2; do for b in old new; do
    bin=$old; [ $b = new ] && bin=$new
    echo "env-$s-t$t $b $(env_bench "$bin" "$s" "$t")"
  done; done; done
  pid=$(busy)
  for t in 1 2; do for b in old new; do
    bin=$old; [ $b = new ] && bin=$new
    echo "busy-env-b-t$t $b $(env_bench "$bin" b "$t")"
    echo "busy-train-re-ppo-t$t $b $(train_bench "$bin" re-ppo "$t")"
  done; done
  kill "$pid"
  for m in re-ppo omi-ppo drpar-ppo ppo; do for b in old new; do
    bin=$old; [ $b = new ] && bin=$new
    echo "train-$m-t2 $b $(train_bench "$bin" "$m" 2)"
  done; done
  for b in old new; do
    bin=$old; [ $b = new ] && bin=$new
    "$bin" bench nn --json | python3 -c "import json,sys; d=json.load(sys.stdin); print('nn-w1-ms $b', round(d['w1_ms'],3)); print('nn-w2-us $b', round(d['w2_us'],1))"
  done
done
