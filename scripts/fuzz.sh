#!/usr/bin/env bash
# Builds the libFuzzer harnesses (fuzz/fuzz_*.cpp) with clang, ASan and UBSan into .build-fuzz/
# and runs each for SECONDS (default 600) on one core, starting from its seed corpus
# (fuzz/corpus/<name>, read only; new inputs go to .build-fuzz/corpus/<name>).
#   scripts/fuzz.sh [SECONDS] [NAME...]      (make fuzz FUZZ_SECONDS=600)
# A crash or sanitizer report stops that harness; its input is written to
# fuzz/regressions/<name>/ so that the replay ctest (replay_<name>) keeps it. Summary lines
# (executions, coverage, corpus, findings) go to .build-fuzz/summary.txt. Not part of make test.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seconds="${1:-600}"
shift || true
build="${GOHOME_FUZZ_DIR:-$root/.build-fuzz}"
command -v clang++ >/dev/null || { echo "[fuzz] clang++ not found: apt-get install clang"; exit 1; }
export PATH="/usr/bin:$PATH"
flags="-O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined,fuzzer-no-link -fno-sanitize-recover=all"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_CXX_FLAGS_DEBUG="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DGOHOME_WITH_ROS=OFF -DGOHOME_BUILD_PYTHON=OFF -DGOHOME_BUILD_TESTS=OFF -DGOHOME_FUZZ=ON > "$build.log" 2>&1 \
  || { tail -30 "$build.log"; echo "[fuzz] configure failed (log: $build.log)"; exit 1; }
names=("$@")
if [ ${#names[@]} -eq 0 ]; then
  for f in "$root"/fuzz/fuzz_*.cpp; do names+=("$(basename "$f" .cpp)"); done
  names+=(fuzz_ros_conversions)
fi
core_names=()
for n in "${names[@]}"; do [ "$n" = fuzz_ros_conversions ] || core_names+=("$n"); done
ninja -C "$build" -j"${GOHOME_JOBS:-$(nproc)}" gohome_sim "${core_names[@]}" >> "$build.log" 2>&1 \
  || { tail -40 "$build.log"; echo "[fuzz] build failed (log: $build.log)"; exit 1; }
if [[ " ${names[*]} " == *" fuzz_ros_conversions "* ]]; then
  # The nodelet's message path: the ROS helpers and the generated message headers of the catkin
  # workspace (make build), compiled here with clang and the sanitizers, on the fuzz build's core.
  ws="$root/.ws"
  [ -f "$ws/devel/include/gohome/TrackedObjectArray.h" ] \
    || { echo "[fuzz] fuzz_ros_conversions needs the catkin workspace: run make build first"; exit 1; }
  clang++ -std=c++17 $flags -fsanitize=fuzzer -I"$root/include" -I"$ws/devel/include" \
    -I"$ws/build/gohome/lcm_gen" -isystem /usr/include/eigen3 \
    "$root/fuzz/ros/fuzz_ros_conversions.cpp" "$root/src/ros/conversions.cpp" "$root/src/ros/track_history.cpp" \
    "$build/libgohome_sim.a" "$build/libgohome_core.a" -ltf2 -lrostime -lcpp_common -lconsole_bridge \
    -fsanitize=address,undefined -o "$build/fuzz_ros_conversions" >> "$build.log" 2>&1 \
    || { tail -40 "$build.log"; echo "[fuzz] fuzz_ros_conversions build failed (log: $build.log)"; exit 1; }
fi
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:allocator_may_return_null=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
status=0
: > "$build/summary.txt"
for name in "${names[@]}"; do
  corpus="$build/corpus/$name"
  artifacts="$build/artifacts/$name"
  mkdir -p "$corpus" "$artifacts"
  echo "[fuzz] $name for $seconds s"
  log="$build/$name.log"
  if "$build/$name" -max_total_time="$seconds" -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1 \
       -artifact_prefix="$artifacts/" "$corpus" "$root/fuzz/corpus/$name" > "$log" 2>&1; then
    result="no finding"
  else
    result="FINDING"
    status=1
    mkdir -p "$root/fuzz/regressions/$name"
    cp "$artifacts"/* "$root/fuzz/regressions/$name/" 2>/dev/null || true
  fi
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*' || echo "?")
  ft=$(grep -o 'ft: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*' || echo "?")
  units=$(find "$corpus" -type f | wc -l)
  line="$name: $seconds s, $execs executions, coverage $cov edges ($ft features), corpus $units inputs, $result"
  echo "[fuzz] $line"
  echo "$line" >> "$build/summary.txt"
done
exit $status
