#!/usr/bin/env bash
# Builds everything: the catkin workspace .ws/ (core, tests, ROS parts) and the editable install
# of training/ into .venv (which builds the bindings, gohome_training._core).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
export PATH="/usr/bin:$PATH"   # Debian's python for catkin (see scripts/env.sh)
ws="${GOHOME_WS:-.ws}"   # another workspace dir (e.g. .ws-ros) for parallel work; env.sh uses .ws
mkdir -p "$ws/src" "$ws/devel/lib/python3/dist-packages"   # before catkin's first configure, or Python rostests get an empty PYTHONPATH
[ -L "$ws/src/gohome" ] || ln -sfn "$root" "$ws/src/gohome"
jobs="${GOHOME_JOBS:-$(nproc)}"
# catkin_make gives the devel space (setup.bash) that roslaunch/rostest need.
catkin_make -C "$ws" --use-ninja -j"$jobs" \
  -DCMAKE_BUILD_TYPE=Release \
  -DPYTHON_EXECUTABLE=/usr/bin/python3 -DPython3_EXECUTABLE=/usr/bin/python3 \
  "$@" > "$ws/build.log" 2>&1 || { tail -60 "$ws/build.log"; echo "[build] failed, full log: $ws/build.log"; exit 1; }
echo "[build] ok (log: $ws/build.log)"
if [ -x .venv/bin/pip ] && [ -f training/pyproject.toml ]; then
  # The training package, editable, with its extension _core built by scikit-build-core under
  # training/build/ (incremental: a few seconds when nothing changed). Every call, so that a
  # change of the core or the bindings reaches Python.
  rm -f training/gohome_training/_core*.so   # left in the source tree by builds before this one
  .venv/bin/pip install -q --no-deps --no-build-isolation -e training > "$ws/pip-training.log" 2>&1 \
    || { tail -40 "$ws/pip-training.log"; echo "[build] pip install -e training failed, log: $ws/pip-training.log"; exit 1; }
  echo "[build] training package ok (log: $ws/pip-training.log)"
fi
