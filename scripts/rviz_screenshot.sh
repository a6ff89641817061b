#!/usr/bin/env bash
# A screenshot of RViz showing the demo (docs/img/rviz_demo.png): the demo with --rviz, slowed
# down, under a virtual X server, captured while the predictions are on screen. Needs
# `apt-get install rviz xvfb xauth imagemagick` (not part of make setup) and the build.
#   scripts/rviz_screenshot.sh [OUT.png]
# The screen is captured every 2 s while the demo runs; the last capture that is not blank wins.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
case "${1:-}" in -h|--help) sed -n '2,6p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;; esac
png="${1:-$root/docs/img/rviz_demo.png}"
for tool in rviz xvfb-run import; do
  command -v "$tool" > /dev/null || { echo "rviz_screenshot.sh: $tool not found (apt-get install rviz xvfb xauth imagemagick)" >&2; exit 2; }
done
# shellcheck disable=SC1091
source "$root/scripts/env.sh"
export LIBGL_ALWAYS_SOFTWARE=1   # Mesa's llvmpipe: no GPU on the virtual display
frames="$(mktemp -d)"; trap 'rm -rf "$frames"' EXIT
mkdir -p "$root/out"
xvfb-run -a -s "-screen 0 1280x800x24" bash -c '
  "$1/scripts/demo.sh" --rviz --rate 0.25 > "$1/out/rviz_demo.log" 2>&1 & demo=$!
  i=0
  while kill -0 "$demo" 2> /dev/null; do
    sleep 2; i=$((i + 1)); import -window root "$(printf "%s/%03d.png" "$2" "$i")" 2> /dev/null || true
  done
  wait "$demo"' _ "$root" "$frames" || { tail -20 "$root/out/rviz_demo.log"; exit 1; }
best=""
for f in "$frames"/*.png; do
  [ -f "$f" ] || continue
  # A blank screen (RViz not up yet, or gone) has no contrast.
  if [ "$(convert "$f" -format '%[fx:standard_deviation > 0.05 ? 1 : 0]' info:)" = 1 ]; then best="$f"; fi
done
[ -n "$best" ] || { echo "rviz_screenshot.sh: every capture was blank (log: out/rviz_demo.log)" >&2; exit 1; }
cp "$best" "$png"
echo "rviz_screenshot.sh: wrote $png, capture $(basename "$best" .png) (demo log: out/rviz_demo.log)"
