#!/usr/bin/env bash
# Runs the pipeline benchmark (bench_pipeline) and prints its per-stage table.
#   scripts/bench.sh [PATH_TO_bench_pipeline] [bench_pipeline options...]
# Without a path the binary of the catkin workspace (.ws) is used. Without --weights it runs the
# bundled models/gohome_interaction.safetensors (its config: top_k, radius) when present.
# `make bench` calls this with scripts/env.sh sourced. Results of a run are recorded in
# docs/benchmarks.md.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin=""
if [ $# -gt 0 ] && [ -x "$1" ] && [ ! -d "$1" ]; then
  bin="$1"
  shift
else
  for candidate in "$root/.ws/devel/lib/gohome/bench_pipeline" "$root/.ws/build/gohome/bench_pipeline" \
                   "$root/.ws/build/bench_pipeline"; do
    if [ -x "$candidate" ]; then bin="$candidate"; break; fi
  done
  if [ -z "$bin" ]; then
    bin="$(find "$root/.ws" -type f -name bench_pipeline -perm -u+x 2>/dev/null | head -n1 || true)"
  fi
fi
if [ -z "$bin" ]; then
  echo "[bench] bench_pipeline not found under $root/.ws; run 'make build' or pass its path" >&2
  exit 1
fi
echo "[bench] $bin"
echo "[bench] machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')"
weights=()
bundled="$root/models/gohome_interaction.safetensors"
if [[ " $* " != *" --weights "* && -f "$bundled" ]]; then weights=(--weights "$bundled"); fi
exec "$bin" "${weights[@]}" "$@"
