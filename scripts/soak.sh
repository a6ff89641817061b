#!/usr/bin/env bash
# Soak test of the predictor nodelet (not in CI): real INTERACTION tracks looped at 10 Hz with
# about AGENTS objects per message, maps swapped every SWAP seconds (default 300), TF gaps and bursts of bad
# messages (scripts/soak_driver has the details), for MINUTES. Then scripts/soak_report.py
# writes the figures (RSS growth, latency percentiles against the 100 ms period, counts) and a
# PNG of RSS and latency over time.
#
#   scripts/soak.sh [--minutes 30] [--agents 100] [--threads 2] [--map-swap 300] [--calm] [--out DIR]
#
# --calm: no map swap, TF gap or bad message: the nodelet's latency on real data alone (the
# latency bench of docs/benchmarks.md: --calm --agents 30 --minutes 3).
# Needs the build (make build) and ../shared/data (or $GOHOME_DATA). Output: DIR (default
# out/soak/): soak.csv, soak.json, soak.png, soak.md, launch.log.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
minutes=30 agents=100 threads=2 swap=300 out="$root/out/soak"
usage() { sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//'; }
gap=120 burst=60
while [ $# -gt 0 ]; do
  case "$1" in
    --minutes|--agents|--threads|--map-swap|--out)
      [ $# -ge 2 ] || { echo "soak.sh: $1 needs a value" >&2; exit 2; }
      case "$1" in
        --minutes) minutes="$2" ;; --agents) agents="$2" ;; --threads) threads="$2" ;;
        --map-swap) swap="$2" ;; --out) out="$2" ;;
      esac
      shift 2 ;;
    --calm) swap=1.0e9 gap=1.0e9 burst=1.0e9; shift ;;
    -h|--help) usage; exit 0 ;;
    *) echo "soak.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done
for v in "$minutes" "$agents" "$threads" "$swap"; do
  [[ "$v" =~ ^[0-9]+([.][0-9]+)?(e[0-9]+)?$ ]] || { echo "soak.sh: '$v' is not a positive number" >&2; exit 2; }
done
# shellcheck disable=SC1091
source "$root/scripts/env.sh"
data="${GOHOME_DATA:-$root/../shared/data}"
tracks="$data/interaction/recorded_trackfiles"
maps="$data/interaction/maps"
[ -d "$tracks" ] || { echo "soak.sh: no INTERACTION tracks under $tracks (set GOHOME_DATA)" >&2; exit 2; }
# Two locations: their first (validation) recordings, swapped every $swap s.
recs=""
for loc in DR_USA_Roundabout_FT DR_USA_Intersection_MA; do
  f="$(ls "$tracks/$loc"/vehicle_tracks_*.csv* 2>/dev/null | head -n1 || true)"
  [ -n "$f" ] && [ -f "$maps/$loc.osm" ] || { echo "soak.sh: no recording or map of $loc" >&2; exit 2; }
  recs="$recs${recs:+, }[\"$f\", \"$maps/$loc.osm\"]"
done
mkdir -p "$out"
out="$(cd "$out" && pwd)"
cat > "$out/predictor_overrides.yaml" <<YAML
threads: $threads
lcm_enabled: false
YAML
export ROS_HOME="${ROS_HOME:-$(mktemp -d)}"
export ROS_HOSTNAME="${ROS_HOSTNAME:-localhost}"
port=$(( 20000 + RANDOM % 20000 ))
export ROS_MASTER_URI="http://localhost:$port"
duration="$(python3 -c "print(float('$minutes') * 60)")"
echo "[soak] $minutes min, about $agents objects per message, $threads predictor threads; output $out"
rm -f "$out/soak.csv" "$out/soak.json"
set +e
timeout "$(python3 -c "print(int(float('$duration')) + 180)")" roslaunch -p "$port" gohome soak.launch \
  out_prefix:="$out/soak" extra_config:="$out/predictor_overrides.yaml" recordings:="[$recs]" \
  agents:="$agents" duration:="$duration" map_swap_period:="$swap" \
  tf_gap_period:="$gap" bad_burst_period:="$burst" > "$out/launch.log" 2>&1
rc=$?
set -e
if [ ! -f "$out/soak.json" ]; then
  echo "[soak] the driver wrote no summary (roslaunch exit $rc); see $out/launch.log" >&2
  tail -20 "$out/launch.log" >&2
  exit 1
fi
"$root/.venv/bin/python" "$root/scripts/soak_report.py" "$out/soak" --log "$out/launch.log"
