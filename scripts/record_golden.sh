#!/usr/bin/env bash
# Re-records test/ros/golden/regression.json, the golden output of the ROS regression rostest
# (docs/ros.md): builds (so the golden comes from the current code and test data), then runs
# test/ros/regression.test once with record_golden:=true. That run plays the scenario in lockstep
# and writes the file only if its lockstep checks and the bundled model's ground-truth bounds
# (minADE/minFDE, independent of any golden file) pass; the file stores the sha256 of
# models/gohome_interaction.safetensors and of the scenario. If any test of the run fails, the
# previous file is put back. Review the printed numbers and the diff before committing.
#
#   scripts/record_golden.sh
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
golden="$root/test/ros/golden/regression.json"
"$root/scripts/build.sh"
# shellcheck disable=SC1091
source "$root/scripts/env.sh"
export ROS_HOME="${ROS_HOME:-$(mktemp -d)}"   # rostest logs and rospack cache, out of $HOME
data="$root/.ws/devel/share/gohome/test_data"
log="$(mktemp)"
backup="$(mktemp)"
had_golden=0
if [ -f "$golden" ]; then cp "$golden" "$backup"; had_golden=1; fi
set +e
# rostest exits 0 even when a test fails: the verdict is its " * RESULT: " line.
rostest --text gohome regression.test weights:="$data/random_weights.safetensors" \
  scenario:="$data/regression" record_golden:=true > "$log" 2>&1
set -e
grep -E "RECORDED golden|vs ground truth|steps played|equal loop 1|AssertionError|RESULT:" "$log" | sed 's/\x1b\[[0-9;]*m//g'
if ! grep -q "RESULT: SUCCESS" "$log" || ! grep -q "RECORDED golden output" "$log"; then
  if [ "$had_golden" = 1 ]; then cp "$backup" "$golden"; else rm -f "$golden"; fi
  echo "[record_golden] FAILED: nothing recorded, $golden left as it was (full log: $log)"
  exit 1
fi
echo "[record_golden] wrote $golden (full log: $log); review it, then commit it with the model"
