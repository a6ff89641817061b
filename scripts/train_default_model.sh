#!/usr/bin/env bash
# Trains the bundled default model in two stages, and once both are complete chooses the sampler
# settings on validation and regenerates docs/tuning.md and docs/results.md:
#   1. training/configs/interaction10_laneframe.yaml: all 10 INTERACTION locations plus the
#      CommonRoad and ScenarioNet training files, 48 epochs, lanes encoded in their own frame, the
#      heatmap loss summed per sample;
#   2. training/configs/interaction10_sublanes.yaml: from stage 1's final weights, 40 epochs at a
#      lower learning rate over windows every 0.5 s, with lanelets wider than 8 m split into
#      parallel sub-lanes (model.lane_max_width).
#
#   scripts/train_default_model.sh [--budget 150m] [OUT_DIR]
#
# OUT_DIR (default: models/runs, in the repository) gets interaction10_laneframe/ and
# interaction10_sublanes/, whose checkpoint_last.pt (weights, Adam state, position in the run;
# about 5 MB, overwritten in place) and metrics.jsonl are all a resume needs: commit them, and the
# same command goes on from there on any machine. Epoch checkpoints and TensorBoard logs beside
# them are not tracked.
# --budget (minutes, or with a unit: 150m, 2h): wall-clock time for this call. Training stops
# cleanly when it is spent (checkpoint written) and the script exits with status 75; run it again
# to go on, to the result an uninterrupted run gets. A checkpoint is written every 5 minutes too.
# The feature caches (stage 1 about 7.5 GB, stage 2 about 15 GB; a few minutes each on 2 cores)
# go to $GOHOME_CACHE_DIR (default ~/.cache/gohome/features) and are rebuilt where the data or
# the features change.
# GOHOME_TRAIN_PROCS (default 2): training processes (torchrun, gloo), one core each.
# GOHOME_TRAIN_DEVICE=cuda trains in one process on a GPU (docs/training.md, "On a GPU").
# GOHOME_RECIPE_SMOKE=1 runs the whole script at toy scale (a few steps, a small tuning grid)
# and writes the model and docs under OUT_DIR/install instead of the repository: the test of
# this script (training/tests/test_recipe_smoke.py).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
usage() { awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "$0"; }  # the header
budget=""
out=""
while [ $# -gt 0 ]; do
  case "$1" in
    --budget) [ $# -ge 2 ] || { echo "train_default_model.sh: --budget needs a value" >&2; exit 2; }
              budget="$2"; shift 2 ;;
    --budget=*) budget="${1#--budget=}"; shift ;;
    -h|--help) usage; exit 0 ;;
    -*) echo "train_default_model.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    *) [ -z "$out" ] || { echo "train_default_model.sh: one OUT_DIR only" >&2; exit 2; }
       out="$1"; shift ;;
  esac
done
budget_minutes=""
if [ -n "$budget" ]; then
  case "$budget" in
    *h) n="${budget%h}"; mult=60 ;;
    *m) n="${budget%m}"; mult=1 ;;
    *) n="$budget"; mult=1 ;;
  esac
  [[ "$n" =~ ^[0-9]+([.][0-9]+)?$ ]] || { echo "train_default_model.sh: --budget $budget is not minutes (150m, 2h)" >&2; exit 2; }
  budget_minutes="$(python3 -c "print(float('$n') * $mult)")"
fi
start_s=$(date +%s)
# shellcheck disable=SC1091
source "$root/scripts/env.sh"
out="${out:-$root/models/runs}"
mkdir -p "$out" && out="$(cd "$out" && pwd)"  # absolute: the script changes directory
cd "$root/training"
cache="${GOHOME_CACHE_DIR:-$HOME/.cache/gohome/features}"
export GOHOME_CACHE_DIR="$cache"  # tune_sampler.py and make_results.py read the same cache
procs="${GOHOME_TRAIN_PROCS:-2}"
device="${GOHOME_TRAIN_DEVICE:-cpu}"
run_dir="$out/interaction10_laneframe"     # stage 1
stage2_dir="$out/interaction10_sublanes"   # stage 2: the bundled model
common=("samples.cache_dir=$cache" "train.device=$device" train.progress=false resume=auto)
config=(--config configs/interaction10_laneframe.yaml "${common[@]}")
smoke=()
tune_args=()
results_args=()
dest="$root"   # where models/ and docs/ are written
if [ "${GOHOME_RECIPE_SMOKE:-0}" = 1 ]; then
  smoke=(train.epochs=2 train.samples_per_epoch=32 train.batch_size=8 'train.lr_milestones=[1]'
         eval.windows=16 eval.max_samples=16 'data=splits:train,locations=DR_USA_Roundabout_EP'
         'val_data=splits:val,locations=DR_USA_Roundabout_EP')
  config+=("${smoke[@]}")
  tune_args=(--data splits:val,locations=DR_USA_Roundabout_EP --windows 24 --top-k 12 16 --radius 1.4 1.8 --mean-shift-steps 0 3)
  results_args=(--windows 24 --stride 300 --locations DR_USA_Roundabout_EP --no-torch)
  dest="$out/install"
  mkdir -p "$dest/models" "$dest/docs"
fi
remaining() {  # minutes of the budget left, or nothing without a budget
  [ -n "$budget_minutes" ] || return 0
  python3 -c "print(max(0.0, $budget_minutes - ($(date +%s) - $start_s) / 60.0))"
}

gohome-cache "${config[@]}" --workers "$(nproc)"

if [ "$device" != cpu ] || [ "$procs" = 1 ]; then
  train=(gohome-train)
else
  train=(torchrun --standalone --nproc_per_node "$procs" -m gohome_training.train)
fi
# train_stage DIR CONFIG...: trains one run into DIR within what is left of the budget; exits
# 75 when the budget is spent first. Whether the run is complete is read from its summary.json
# (torchrun reports a rank's exit status 75, budget spent, as 1), removed first so that a crash
# cannot pass for a finished run. A complete run is re-entered at no cost.
train_stage() {
  local dir="$1"; shift
  local left budget_arg=() rc=0 complete
  left="$(remaining)"
  [ -z "$left" ] || budget_arg=("train.budget_minutes=$left")
  rm -f "$dir/summary.json"
  "${train[@]}" "$@" out_dir="$dir" "${budget_arg[@]}" || rc=$?
  complete="$(python3 -c "import json, sys; print(json.load(open(sys.argv[1]))['complete'])" \
              "$dir/summary.json" 2>/dev/null || echo missing)"
  if [ "$complete" = False ]; then
    echo "train_default_model.sh: the budget is spent; $dir/checkpoint_last.pt holds the run so far." \
         "Run the same command again to go on." >&2
    exit 75
  fi
  if [ "$rc" != 0 ] || [ "$complete" != True ]; then
    echo "train_default_model.sh: training $dir failed (exit status $rc)" >&2
    exit "$(( rc == 0 ? 1 : rc ))"
  fi
}
train_stage "$run_dir" "${config[@]}"
config2=(--config configs/interaction10_sublanes.yaml "${common[@]}" "${smoke[@]}")
gohome-cache "${config2[@]}" --workers "$(nproc)"
train_stage "$stage2_dir" "${config2[@]}" "init_from=$run_dir/checkpoint_last.pt"

# Both stages are complete: sampler settings on validation, the default model, its docs.
untuned="$out/interaction10_untuned.safetensors"
gohome-export --checkpoint "$stage2_dir/checkpoint_last.pt" --out "$untuned"
python "$root/scripts/tune_sampler.py" --models "$untuned" --miss 2.0 1.4 1.8 2.2 2.6 \
  "${tune_args[@]}" --out "$out/tuning.md" --json "$out/tuning.json" > "$out/tune.log" 2>&1
# The lowest validation minFDE6 among the settings with MR6 <= 4 % (the project's target; all
# settings if none reaches it). A plain assignment, so that set -e stops the script when it fails.
choice="$(python "$root/scripts/choose_settings.py" "$out/tuning.json")"
read -r _ TOP_K RADIUS STEPS <<< "$choice"
echo "default model: top_k=$TOP_K sampler_radius=$RADIUS sampler_mean_shift_steps=$STEPS"
default_model="$dest/models/gohome_interaction.safetensors"
gohome-export --checkpoint "$stage2_dir/checkpoint_last.pt" \
  --set "top_k=$TOP_K" "sampler_radius=$RADIUS" "sampler_mean_shift_steps=$STEPS" --out "$default_model"
{
  echo "# Sampler settings on the validation split"
  echo
  echo "Default model (gohome_interaction.safetensors): top_k $TOP_K, radius $RADIUS m, $STEPS mean-shift steps."
  echo "Chosen by scripts/choose_settings.py."
  echo
  sed "s/^# Sampler settings on the validation split/## The grid/" "$out/tuning.md"
} > "$dest/docs/tuning.md"
python "$root/scripts/make_results.py" --models "$default_model" --runs "$run_dir" "$stage2_dir" \
  --out "$dest/docs/results.md" "${results_args[@]}"
