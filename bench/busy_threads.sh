#!/usr/bin/env bash
# One thread against two while another process keeps a core busy, for one or more builds
# of `reppo`, alternated so the machine's noise hits them alike. Usage:
#   bench/busy_threads.sh BINARY [BINARY...] [--rounds N]
# Prints one line per binary, round and thread count, env steps/s: the env B stepped alone
# (64 envs, random actions), PPO and RE-PPO (the paper's settings) training in B, RE-PPO in
# A, and the `strong` recipe in B. The busy process is killed on exit.
set -euo pipefail
rounds=2; bins=()
while [ $# -gt 0 ]; do
  case "$1" in
    --rounds) rounds="$2"; shift 2 ;;
    *) bins+=("$1"); shift ;;
  esac
done
[ ${#bins[@]} -gt 0 ] || { echo "usage: $0 BINARY [BINARY...] [--rounds N]" >&2; exit 2; }
python3 -c 'while 1: pass' & busy=$!
trap 'kill $busy 2>/dev/null || true' EXIT
sps() { "$@" --json | python3 -c 'import json,sys; print(round(json.load(sys.stdin)["steps_per_second"]))'; }
for r in $(seq "$rounds"); do for t in 1 2; do for b in "${bins[@]}"; do
  e=$(sps "$b" env bench --scenario b --envs 64 --seconds 2 --threads "$t")
  p=$(sps "$b" bench train --scenario b --method ppo --steps 40960 --threads "$t")
  a=$(sps "$b" bench train --scenario a --method re-ppo --steps 20480 --threads "$t")
  bb=$(sps "$b" bench train --scenario b --method re-ppo --steps 20480 --threads "$t")
  s=$(sps "$b" bench train --scenario b --recipe strong --steps 16384 --threads "$t")
  echo "busy round $r threads $t $b env-b $e ppo-b $p re-ppo-a $a re-ppo-b $bb strong-b $s"
done; done; done
