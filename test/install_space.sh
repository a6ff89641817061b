#!/usr/bin/env bash
# The install space works on its own: the package's files are copied out of the checkout, built
# and installed with `catkin_make install` (tests off) into an empty prefix, and the copy and its
# build are deleted. With only that prefix's setup.bash sourced (and the Python wheels of .venv),
#   1. every installed piece is where a user looks for it (plugin, node, launch, config, rviz,
#      models, core library + headers + CMake config, LCM headers and Python types, tools);
#   2. the Python the nodes import (gohome_training, its extension, gohome.msg, gohome_lcm) comes
#      from the prefix, not from the checkout (the Python is a fresh venv that borrows .venv's
#      wheels);
#   3. a plain CMake project finds gohome_core, links gohome::core without ROS and predicts;
#   4. `roslaunch gohome demo.launch` runs the demo to its report and PNG.
# Called by scripts/run_tests.sh; `KEEP=1` keeps the temporary folder for a look.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
tmp="$(mktemp -d /tmp/gohome-install.XXXXXX)"
[ "${KEEP:-0}" = 1 ] || trap 'rm -rf "$tmp"' EXIT
fail() { echo "[install] FAILED: $*"; exit 1; }
ws="$tmp/ws" prefix="$tmp/install"
mkdir -p "$ws/src/gohome"
# The package's files as git sees them (tracked and new, not ignored): no build outputs.
(cd "$root" && git ls-files -z --cached --others --exclude-standard | grep -zv '^models/runs/' \
  | xargs -0 tar -cf - 2>/dev/null) | tar -xf - -C "$ws/src/gohome"

echo "[install] catkin_make install into $prefix (tests off)"
(
  export PATH="/usr/bin:$PATH"
  catkin_make -C "$ws" --use-ninja -j"${GOHOME_JOBS:-$(nproc)}" install \
    -DCMAKE_BUILD_TYPE=Release -DCATKIN_ENABLE_TESTING=OFF -DCMAKE_INSTALL_PREFIX="$prefix" \
    -DPYTHON_EXECUTABLE=/usr/bin/python3 -DPython3_EXECUTABLE=/usr/bin/python3 > "$tmp/build.log" 2>&1
) || { tail -40 "$tmp/build.log"; fail "catkin_make install (log above)"; }
grep -q 'test_predictor' "$ws/build/build.ninja" && fail "CATKIN_ENABLE_TESTING=OFF still built tests"
rm -rf "$ws"   # the source tree and its build are gone from here on
# (catkin builds libraries shared; a plain CMake build of the core gives libgohome_core.a.)

# A shell that knows only the system, the install space and the Python wheels of .venv. Not .venv
# itself: its editable install of gohome_training (make build) hooks the imports of that name,
# ahead of any path. A fresh venv sees .venv's wheels through a .pth file instead, which loads
# no hook.
/usr/bin/python3 -m venv --system-site-packages "$tmp/pyenv"
"$root/.venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])' \
  > "$("$tmp/pyenv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/_gohome_wheels.pth"
run() {
  env -i HOME="$tmp" PATH="$tmp/pyenv/bin:/usr/bin:/bin" ROS_HOSTNAME=localhost ROS_HOME="$tmp/ros" \
    bash -c 'set +u; source "$1/setup.bash"; shift; "$@"' _ "$prefix" "$@"
}

share="$prefix/share/gohome"
for f in "$share/package.xml" "$share/nodelet_plugins.xml" "$share/launch/predictor.launch" \
         "$share/launch/demo.launch" "$share/config/predictor.yaml" "$share/rviz/gohome.rviz" \
         "$share/models/gohome_interaction.safetensors" "$share/models/MODEL_CARD.md" \
         "$share/lcm_types/gohome_predictions.lcm" \
         "$prefix/lib/libgohome_ros.so" "$prefix/lib/libgohome_core.so" \
         "$prefix/lib/cmake/gohome_core/gohome_coreConfig.cmake" \
         "$prefix/include/gohome/predictor.hpp" "$prefix/include/gohome_lcm/predictions_t.hpp" \
         "$prefix/lib/gohome/predictor_node" "$prefix/lib/gohome/demo_evaluator" \
         "$prefix/lib/gohome/map_loader" "$prefix/lib/gohome/scenario_player" \
         "$prefix/lib/gohome/gohome_generate" "$prefix/lib/gohome/gohome_random_weights"; do
  [ -e "$f" ] || fail "not installed: ${f#"$prefix"/}"
done
[ -e "$prefix/include/gohome/sim" ] && fail "the scene generator's headers are installed"
[ "$(run rospack find gohome)" = "$share" ] || fail "rospack find gohome is not $share"

# Python: everything the nodes import resolves inside the prefix.
run python3 - "$prefix" <<'EOF' || fail "Python imports do not come from the install space"
import sys, importlib
prefix = sys.argv[1]
for name in ("gohome_training", "gohome_training._core", "gohome_training.datasets.lanelet2_osm",
             "gohome.msg", "gohome_lcm"):
    f = importlib.import_module(name).__file__
    assert f.startswith(prefix), f"{name} imported from {f}"
    print(f"[install] {name}: {f[len(prefix) + 1:]}")
EOF

# The core's glibc-hwcaps builds (CMakeLists.txt) are installed, and the loader takes the best one
# this CPU runs, the x86-64-v3 one when kept off AVX-512, the baseline one when kept off AVX2 too.
if [ "$("$root/test/hwcaps_level.sh")" != other ]; then
  for level in x86-64-v3 x86-64-v4; do
    [ -e "$prefix/lib/glibc-hwcaps/$level/libgohome_core.so" ] || fail "not installed: lib/glibc-hwcaps/$level/libgohome_core.so"
  done
fi
while IFS= read -r mask <&3; do
  want="$(GLIBC_TUNABLES="$mask" "$root/test/hwcaps_level.sh")"
  got="$(run env GLIBC_TUNABLES="$mask" python3 -c 'from gohome_training import _core; print(_core.core_build_level())')"
  [ "$got" = "$want" ] || fail "GLIBC_TUNABLES='$mask': the install space loaded the $got build of the core, the loader's level is $want"
  echo "[install] GLIBC_TUNABLES='$mask': the $got build of the core"
done 3< <("$root/test/hwcaps_level.sh" --masks)

# A plain CMake consumer of the core (no ROS, no catkin).
env -i HOME="$tmp" PATH="/usr/bin:/bin" cmake -S "$root/examples/core_consumer" -B "$tmp/consumer" \
  -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release > "$tmp/consumer.log" 2>&1 \
  && cmake --build "$tmp/consumer" >> "$tmp/consumer.log" 2>&1 \
  || { tail -30 "$tmp/consumer.log"; fail "examples/core_consumer does not build against the install"; }
# (in an empty environment: the checkout's sourced workspace would put its own core on
# LD_LIBRARY_PATH, ahead of the consumer's RUNPATH into the prefix)
env -i HOME="$tmp" PATH="/usr/bin:/bin" "$tmp/consumer/gohome_core_consumer" "$share/models/gohome_interaction.safetensors" \
  || fail "examples/core_consumer does not predict"

# The demo from the install space alone (installed tools make its scenario).
demo="$tmp/demo"
mkdir -p "$demo"
run "$prefix/lib/gohome/gohome_generate" --layout intersection4 --seed 1 --agents 8 --duration 8 \
  --name demo --out-dir "$demo" > /dev/null
port=$(( 20000 + RANDOM % 20000 ))
set +e
run env ROS_MASTER_URI="http://localhost:$port" timeout 300 roslaunch -p "$port" gohome demo.launch \
  map_file:="$demo/demo.osm" tracks_file:="$demo/demo_tracks.csv" \
  model_path:="$share/models/gohome_interaction.safetensors" output_png:="$demo/demo.png" \
  > "$demo/launch.log" 2>&1
set -e
if [ ! -s "$demo/demo.png" ] || ! grep -q '^mean over' "$demo/launch.log"; then
  tail -40 "$demo/launch.log"; fail "roslaunch gohome demo.launch from the install space"
fi
grep '^mean over' "$demo/launch.log" | sed 's/^/[install] demo: /'
grep -q "$root" "$demo/launch.log" && fail "the demo's log names the checkout ($root)"
echo "[install] ok: the install space works without the source tree"
