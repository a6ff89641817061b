#!/usr/bin/env bash
# Builds the core, its tools and its gtests with AddressSanitizer and UndefinedBehaviorSanitizer
# (no ROS, no Python bindings: those are built and tested without sanitizers) into
# .build-sanitize/, runs every core gtest under them (also on the forced plain kernel), and one
# short predictor run of the bundled model on a synthetic scene. Any sanitizer report fails.
#   scripts/sanitize.sh          (make sanitize; part of make test)
# Eigen's own assertions are on in this build (no EIGEN_NO_DEBUG), so out-of-range block access
# fails too. The allocation-counting test is skipped here: ASan owns the allocator.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${GOHOME_SANITIZE_DIR:-$root/.build-sanitize}"
jobs="${GOHOME_JOBS:-$(nproc)}"
flags="-O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all"
export PATH="/usr/bin:$PATH"  # Debian's cmake and compilers
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="$flags" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DGOHOME_WITH_ROS=OFF -DGOHOME_BUILD_PYTHON=OFF -DGOHOME_BUILD_TESTS=ON > "$build.log" 2>&1 \
  || { tail -30 "$build.log"; echo "[sanitize] configure failed (log: $build.log)"; exit 1; }
ninja -C "$build" -j"$jobs" >> "$build.log" 2>&1 \
  || { tail -40 "$build.log"; echo "[sanitize] build failed (log: $build.log)"; exit 1; }
# halt_on_error: the first report ends the run with a non-zero status.
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
(cd "$build" && ctest --output-on-failure -j1)
"$build/gohome_predict_demo" --weights "$root/models/gohome_interaction.safetensors" \
  --layout roundabout --agents 12 > "$build/predict_demo.txt"
grep -q "minFDE" "$build/predict_demo.txt" || { cat "$build/predict_demo.txt"; echo "[sanitize] predictor run printed no result"; exit 1; }
echo "[sanitize] ok: core gtests and a predictor run clean under ASan+UBSan"
