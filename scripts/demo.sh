#!/usr/bin/env bash
# `make demo`: generate a synthetic scenario, play it through map_loader, scenario_player and the
# predictor nodelet in sim time, print ADE/FDE per object and write a PNG. Needs only the build
# (no ../shared). Run with scripts/env.sh sourced. Output: out/demo/.
#   scripts/demo.sh [--rviz] [--rate R]
# --rviz also starts RViz with rviz/gohome.rviz (needs the rviz package and a display);
# --rate R plays the scenario at R times real time (default 2).
set -euo pipefail
root="${GOHOME_ROOT:-$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)}"
rviz=false rate=2.0
while [ $# -gt 0 ]; do
  case "$1" in
    --rviz) rviz=true; shift ;;
    --rate) [ $# -ge 2 ] || { echo "demo.sh: --rate needs a value" >&2; exit 2; }
            [[ "$2" =~ ^[0-9]+([.][0-9]+)?$ ]] || { echo "demo.sh: --rate $2 is not a number" >&2; exit 2; }
            rate="$2"; shift 2 ;;
    -h|--help) sed -n '2,7p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "demo.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done
ws="$root/${GOHOME_WS:-.ws}"
bin="$ws/devel/lib/gohome"
out="$root/out/demo"
mkdir -p "$out"
for tool in gohome_generate gohome_random_weights demo_evaluator predictor_node; do
  [ -x "$bin/$tool" ] || { echo "[demo] $bin/$tool is missing: run make build"; exit 1; }
done

"$bin/gohome_generate" --layout intersection4 --seed 1 --agents 8 --duration 8 \
  --name demo --out-dir "$out" >/dev/null
echo "[demo] scenario: $out/demo.osm, $out/demo_tracks.csv (gohome_generate, intersection4, seed 1)"

weights="$root/models/gohome_interaction.safetensors"
if [ -f "$weights" ]; then
  note="trained weights: models/gohome_interaction.safetensors"
else
  weights="$out/random_weights.safetensors"
  "$bin/gohome_random_weights" "$weights" 1 >/dev/null
  note="RANDOM WEIGHTS (no trained model bundled yet): predictions are meaningless"
  echo "[demo] ************************************************************************"
  echo "[demo] models/gohome_interaction.safetensors does not exist yet: this demo runs the"
  echo "[demo] network with RANDOM weights. Its network predictions mean nothing."
  echo "[demo] ************************************************************************"
fi

# A private master port and ROS_HOME, so the demo never meets another ROS graph.
export ROS_HOME="${ROS_HOME:-$(mktemp -d)}"
export ROS_HOSTNAME="${ROS_HOSTNAME:-localhost}"
port=$(( 20000 + RANDOM % 20000 ))
export ROS_MASTER_URI="http://localhost:$port"
log="$out/demo_launch.log"
rm -f "$out/gohome_demo.png"
set +e
timeout 300 roslaunch -p "$port" gohome demo.launch \
  map_file:="$out/demo.osm" tracks_file:="$out/demo_tracks.csv" model_path:="$weights" \
  output_png:="$out/gohome_demo.png" weights_note:="$note" rviz:="$rviz" rate:="$rate" > "$log" 2>&1
rc=$?
set -e
# The evaluator's report: the table and the summary lines.
sed -n '/^GOHOME demo/,/^wrote /p' "$log" | grep -v '^\[' || true
if [ ! -f "$out/gohome_demo.png" ] || ! grep -q "^mean over" "$log"; then
  echo "[demo] FAILED (roslaunch exit $rc); last lines of $log:"
  tail -40 "$log"
  exit 1
fi
echo "[demo] $note"
echo "[demo] PNG: $out/gohome_demo.png   log: $log"
