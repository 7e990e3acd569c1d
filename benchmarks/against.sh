#!/usr/bin/env bash
# Interleaved timings of `prrr run` on experiments/paper.yaml (the whole run, and --no-video --no-mujoco) for this
# checkout and an earlier commit, side by side:
#
#     bash benchmarks/against.sh COMMIT [REPEATS]      # e.g. bash benchmarks/against.sh 8cfe3b5 4
#
# Each run is a new process, its wall time and the CPU time of all its processes measured by
# `python -m benchmarks.bench_paper --measure` (so COMMIT must have that launcher: 8cfe3b5 or later). The earlier
# code runs from a temporary git worktree, through PYTHONPATH, with this checkout's virtual environment (.venv).
# One line per run: repeat, code, mode, {"wall": s, "cpu": s}, load average; medians are the reader's to take.
set -euo pipefail
base=$1
repeats=${2:-2}
root=$(git rev-parse --show-toplevel)
py="$root/.venv/bin/python"
tree=$(mktemp -d)
out=$(mktemp -d)
git -C "$root" worktree add -q --detach "$tree" "$base"
trap 'git -C "$root" worktree remove --force "$tree"; rm -rf "$out"' EXIT
for i in $(seq 1 "$repeats"); do
  for code in "$tree" "$root"; do
    for mode in whole no-video; do
      extra=()
      [ "$mode" = no-video ] && extra=(--no-video --no-mujoco)
      measured=$(cd "$out" && PYTHONPATH="$code" MUJOCO_GL=egl "$py" -m benchmarks.bench_paper --measure \
        "$py" -m prrr run "$root/prrr/experiments/paper.yaml" --out "$out/run" --force --quiet "${extra[@]}")
      name=$([ "$code" = "$root" ] && echo "this checkout" || echo "$base")
      echo "$i | $name | $mode | $measured | load $(cut -d' ' -f1 /proc/loadavg)"
    done
  done
done
