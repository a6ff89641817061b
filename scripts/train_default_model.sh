#!/usr/bin/env bash
# Trains the bundled models from scratch on CPU and regenerates docs/tuning.md and docs/results.md
# (2 cores: about 3 h 20 min on a busy machine, about 2 h 30 min on a quiet one; models/MODEL_CARD.md):
#   stage 1: 6 epochs on windows every 1 s (stride 10), learning rate 1e-3 halved 4 times;
#   stage 2: two fine-tunes of stage 1 (seeds 0 and 1, in parallel, one core each) on every 0.1 s
#            window plus its mirrored copy, 16000 random windows per epoch, 6 epochs;
#   stage 3: each stage-2 model trained on for 5 more epochs at half the learning rate;
#   then, per model, top_k, sampler_radius and sampler_mean_shift_steps chosen on the validation split
#   (scripts/tune_sampler.py, scripts/choose_settings.py). The model with the better choice becomes
#   the default (models/gohome_interaction.safetensors), the other the second ensemble member.
#   scripts/train_default_model.sh [OUT_DIR]
# Interrupted (a session's end, a reboot)? The same command with the same OUT_DIR resumes it: each
# stage continues from its last epoch, with the weights an uninterrupted run would reach.
# GOHOME_TRAIN_DEVICE=cuda (train.device, docs/training.md "On a GPU") trains every stage on the GPU;
# the default is cpu, the path the model card's times were measured on.
# GOHOME_RECIPE_SMOKE=1 runs every stage, choice and output of the recipe at toy scale (2 steps a
# stage, windows every 20 s, a small tuning grid) and writes the models and docs under
# OUT_DIR/install instead of the repository: the test of this script
# (training/tests/test_recipe_smoke.py), a few minutes.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$root/scripts/env.sh"
out="${1:-$root/runs}"
mkdir -p "$out" && out="$(cd "$out" && pwd)"  # absolute: the script changes directory
cd "$root/training"
# Waits for every background job and fails if one did (a plain `wait` returns 0).
wait_all() {
  local pid rc=0
  for pid in $(jobs -p); do wait "$pid" || rc=$?; done
  return "$rc"
}
# resume=auto: run the same command again after an interruption and every stage goes on from its
# last epoch checkpoint (to the weights an uninterrupted run gets); finished stages are skipped.
common=(data=splits:train val_data=splits:val eval.max_samples=300 train.progress=false
        "train.device=${GOHOME_TRAIN_DEVICE:-cpu}" resume=auto)
smoke=()       # appended to every training command: later keys win
tune_args=()
results_args=()
dest="$root"   # where models/ and docs/ are written
if [ "${GOHOME_RECIPE_SMOKE:-0}" = 1 ]; then
  smoke=(samples.stride=200 train.max_steps=2 train.batch_size=8 eval.max_samples=20)
  tune_args=(--stride 200 --top-k 12 16 --radius 1.4 1.8 --mean-shift-steps 0 3)
  results_args=(--stride 200)
  dest="$out/install"
  mkdir -p "$dest/models" "$dest/docs"
fi

gohome-train "${common[@]}" samples.stride=10 train.epochs=6 'train.lr_milestones=[2,3,4,5]' \
  seed=0 out_dir="$out/stage1" "${smoke[@]}"

for seed in 0 1; do
  gohome-train "${common[@]}" samples.stride=1 samples.mirror=true train.samples_per_epoch=16000 \
    train.epochs=6 train.lr=5.0e-4 'train.lr_milestones=[2,4]' seed=$seed \
    init_from="$out/stage1/checkpoint_last.pt" out_dir="$out/finetune_s$seed" "${smoke[@]}" \
    > "$out/finetune_s$seed.log" 2>&1 &
done
wait_all

for seed in 0 1; do
  gohome-train "${common[@]}" samples.stride=1 samples.mirror=true train.samples_per_epoch=16000 \
    train.epochs=5 train.lr=2.5e-4 'train.lr_milestones=[2,4]' seed=$((seed + 10)) \
    init_from="$out/finetune_s$seed/checkpoint_last.pt" out_dir="$out/stage3_s$seed" "${smoke[@]}" \
    > "$out/stage3_s$seed.log" 2>&1 &
done
wait_all

for seed in 0 1; do
  gohome-export --checkpoint "$out/stage3_s$seed/checkpoint_last.pt" --out "$out/s${seed}_untuned.safetensors"
  python "$root/scripts/tune_sampler.py" --models "$out/s${seed}_untuned.safetensors" --miss 2.0 1.4 1.8 2.2 2.6 \
    "${tune_args[@]}" --out "$out/tuning_s$seed.md" --json "$out/tuning_s$seed.json" > "$out/tune_s$seed.log" 2>&1 &
done
wait_all
# Per model: the lowest INTERACTION minFDE6 among the settings with MR6 <= 5 % (the project's
# targets; all settings if none reaches it). The default is the model whose choice is better by the
# same rule; the other keeps the default's radius and steps, as an ensemble shares one sampler.
# (A plain assignment, not `read < <(...)`, so that set -e stops the script when the choice fails.)
choice="$(python "$root/scripts/choose_settings.py" "$out/tuning_s0.json" "$out/tuning_s1.json")"
read -r DEFAULT TOP_K RADIUS STEPS OTHER OTHER_TOP_K <<< "$choice"
echo "default: seed $DEFAULT (top_k=$TOP_K sampler_radius=$RADIUS sampler_mean_shift_steps=$STEPS); seed $OTHER: top_k=$OTHER_TOP_K"
default_model="$dest/models/gohome_interaction.safetensors"
other_model="$dest/models/gohome_interaction_seed$OTHER.safetensors"
rm -f "$dest"/models/gohome_interaction_seed*.safetensors  # the previous second member
gohome-export --checkpoint "$out/stage3_s$DEFAULT/checkpoint_last.pt" \
  --set "top_k=$TOP_K" "sampler_radius=$RADIUS" "sampler_mean_shift_steps=$STEPS" --out "$default_model"
gohome-export --checkpoint "$out/stage3_s$OTHER/checkpoint_last.pt" \
  --set "top_k=$OTHER_TOP_K" "sampler_radius=$RADIUS" "sampler_mean_shift_steps=$STEPS" --out "$other_model"
{
  echo "# Sampler settings on the validation split"
  echo
  echo "Default model (gohome_interaction.safetensors): seed $DEFAULT, top_k $TOP_K, radius $RADIUS m, $STEPS mean-shift steps."
  echo "Second ensemble member (gohome_interaction_seed$OTHER.safetensors): top_k $OTHER_TOP_K, radius $RADIUS m, $STEPS mean-shift steps."
  echo "Chosen by scripts/choose_settings.py."
  for seed in "$DEFAULT" "$OTHER"; do
    echo
    sed "s/^# Sampler settings on the validation split/## Seed $seed/" "$out/tuning_s$seed.md"
  done
} > "$dest/docs/tuning.md"
runs=(stage1 finetune_s0 finetune_s1 stage3_s0 stage3_s1)
for run in "${runs[@]}"; do
  mkdir -p "$dest/models/runs/$run"
  cp "$out/$run/metrics.jsonl" "$dest/models/runs/$run/metrics.jsonl"
done
python "$root/scripts/make_results.py" --models "$default_model" "$other_model" \
  --runs "${runs[@]/#/$dest/models/runs/}" --out "$dest/docs/results.md" "${results_args[@]}"
