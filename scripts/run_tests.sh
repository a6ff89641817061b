#!/usr/bin/env bash
# Runs every test suite: ctest over the catkin build (gtest executables and rostests), pytest,
# the install space on its own (test/install_space.sh), the Python package installed by pip into a
# fresh venv (test/pip_package.sh), and the core gtests again under ASan+UBSan (scripts/sanitize.sh).
# Fails if any suite fails or if a suite ran no test.
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$root/scripts/env.sh"
export ROS_HOME="${ROS_HOME:-$(mktemp -d)}"   # rostest logs and rospack cache, out of $HOME
status=0

echo "=== ctest (gtest + rostest) ==="
ctest_log=$(mktemp)
(cd "$root/.ws/build" && ctest --output-on-failure -j1 2>&1) | tee "$ctest_log"
rc=${PIPESTATUS[0]}
if grep -q "No tests were found" "$ctest_log"; then echo "[test] ctest ran no test"; status=1; fi
[ "$rc" -eq 0 ] || status=1

echo "=== pytest (training) ==="
if [ -d "$root/training/tests" ]; then
  (cd "$root/training" && python -m pytest -q tests)
  rc=$?
  if [ "$rc" -eq 5 ]; then echo "[test] pytest ran no test"; status=1
  elif [ "$rc" -ne 0 ]; then status=1; fi
else
  echo "[test] training/tests missing"; status=1
fi

echo "=== install space (catkin_make install, used without the source tree) ==="
"$root/test/install_space.sh" || status=1

echo "=== pip install ./training into a fresh venv ==="
"$root/test/pip_package.sh" || status=1

echo "=== sanitizers (core gtests and a predictor run under ASan+UBSan) ==="
"$root/scripts/sanitize.sh" || status=1

if [ "$status" -eq 0 ]; then echo "[test] all suites passed"; else echo "[test] FAILED"; fi
exit "$status"
