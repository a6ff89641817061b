#!/usr/bin/env bash
# Builds everything: the catkin workspace .ws/ (core, tests, bindings, ROS parts) and the editable
# install of training/ into .venv.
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
  # Reinstalled when pyproject.toml changes (new entry points), not only when missing.
  stamp=.venv/.gohome-training-pyproject
  if ! .venv/bin/python -c "import gohome_training" 2>/dev/null || ! cmp -s training/pyproject.toml "$stamp"; then
    .venv/bin/pip install -q --no-deps --no-build-isolation -e training
    cp training/pyproject.toml "$stamp"
  fi
fi
