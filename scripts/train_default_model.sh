#!/usr/bin/env bash
# Trains the bundled models from scratch on CPU and regenerates docs/tuning.md and docs/results.md
# (2 cores: about 2 h here, see models/MODEL_CARD.md):
#   stage 1: 6 epochs on windows every 1 s (stride 10), learning rate 1e-3 halved 4 times;
#   stage 2: two fine-tunes of stage 1 (seeds 0 and 1, in parallel, one core each) on every 0.1 s
#            window plus its mirrored copy, 16000 random windows per epoch, 6 epochs;
#   then top_k and sampler_radius chosen on the validation split (scripts/tune_sampler.py) and
#   written into both weights files.
#   scripts/train_default_model.sh [OUT_DIR]
#   TOP_K=.. RADIUS=.. skip the tuning and use these settings.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$root/scripts/env.sh"
out="${1:-$root/runs}"
cd "$root/training"
common=(data=splits:train val_data=splits:val eval.max_samples=300 train.progress=false)

gohome-train "${common[@]}" samples.stride=10 train.epochs=6 'train.lr_milestones=[2,3,4,5]' \
  seed=0 out_dir="$out/stage1"

for seed in 0 1; do
  gohome-train "${common[@]}" samples.stride=1 samples.mirror=true train.samples_per_epoch=16000 \
    train.epochs=6 train.lr=5.0e-4 'train.lr_milestones=[2,4]' seed=$seed \
    init_from="$out/stage1/checkpoint_last.pt" out_dir="$out/finetune_s$seed" \
    > "$out/finetune_s$seed.log" 2>&1 &
done
wait

models=("$root/models/gohome_interaction.safetensors" "$root/models/gohome_interaction_seed1.safetensors")
gohome-export --checkpoint "$out/finetune_s0/checkpoint_last.pt" --out "$out/s0_untuned.safetensors"
if [[ -z "${TOP_K:-}" || -z "${RADIUS:-}" ]]; then
  python "$root/scripts/tune_sampler.py" --models "$out/s0_untuned.safetensors" \
    --out "$root/docs/tuning.md" --json "$out/tuning.json"
  read -r TOP_K RADIUS < <(python - "$out/tuning.json" <<'EOF'
import json, sys
rows = json.load(open(sys.argv[1]))
# The project's targets are on INTERACTION: the lowest minFDE6 among the settings with MR6 <= 5 %
# (all settings if none reaches it).
ok = [r for r in rows if r["interaction"]["MR"] <= 0.05] or rows
best = min(ok, key=lambda r: (round(r["interaction"]["minFDE"], 3), r["interaction"]["MR"]))
print(best["top_k"], best["radius"])
EOF
  )
fi
echo "settings: top_k=$TOP_K sampler_radius=$RADIUS"
for seed in 0 1; do
  gohome-export --checkpoint "$out/finetune_s$seed/checkpoint_last.pt" \
    --set "top_k=$TOP_K" "sampler_radius=$RADIUS" --out "${models[$seed]}"
done
for run in stage1 finetune_s0 finetune_s1; do
  mkdir -p "$root/models/runs/$run"
  cp "$out/$run/metrics.jsonl" "$root/models/runs/$run/metrics.jsonl"
done
python "$root/scripts/make_results.py" --models "${models[@]}" \
  --runs "$root/models/runs/stage1" "$root/models/runs/finetune_s0" "$root/models/runs/finetune_s1"
