# GOHOME training configuration. Every key can be overridden on the command line as key=value
# (dotted for nested keys), e.g.  gohome-train train.epochs=2 data=synthetic:scenes=4 out_dir=runs/x
seed: 0

# Scenario sources, "<name>[:<argument>]" (gohome_training/data.py: SOURCES / load_source).
data: synthetic:scenes=32,seed=0
val_data: synthetic:scenes=4,seed=1000

# Overrides of gohome::ModelConfig; every other key takes the C++ default (include/gohome/config.hpp).
model: {}

samples:
  stride: 10            # steps between two t_now of one target
  cache_dir: null       # on-disk feature cache of file sources (feature_cache.py); null:
                        # $GOHOME_CACHE_DIR, else ~/.cache/gohome/features. Synthetic sources are
                        # featurized into memory.
  cache_workers: null   # processes that build cache shards (null: one per CPU)
  mirror: false         # also train on every training scenario mirrored across y = 0
                        # (datasets/augment.py; validation is never mirrored)
  history_cut: 0.0      # share of training windows whose target keeps only its k most recent
                        # states (k uniform in 1..hist_steps-1), as a young track's would
                        # (datasets/augment.py: cut_target_history)

train:
  epochs: 16
  batch_size: 32
  lr: 1.0e-3
  lr_milestones: [3, 6, 9, 13]   # epochs after which the learning rate is halved
  lr_gamma: 0.5
  num_workers: 1       # DataLoader worker processes (a batch takes ~0.1 s to load: one keeps up)
  threads: 1           # torch intra-op threads per training process; with a worker on a 2-core
                       # machine, 2 oversubscribe the cores and a step gets several times slower
  device: cpu           # cpu, cuda, cuda:N, or auto (cuda when torch sees a GPU, else cpu);
                        # cuda trains in one process (torchrun/DDP stays on CPU with gloo)
  max_steps: null       # stop after this many optimizer steps (smoke tests)
  samples_per_epoch: null  # windows per epoch (null: all of them); epochs walk through one random
                           # permutation of the windows after another, so none repeats within a pass
  checkpoint_minutes: 5 # minutes between mid-epoch checkpoints (checkpoint_last.pt); 0: epoch ends only
  budget_minutes: null  # stop cleanly after this much wall-clock time (exit status 75); resume=auto goes on
  grad_clip: null
  log_every: 20         # steps between TensorBoard step scalars
  progress: true        # tqdm bars

loss:
  heatmap_sigma: 1.0    # metres, Gaussian target around the ground-truth end point
  heatmap_reduction: pixel_mean  # pixel_mean: Eq. 1's 1/P; sample_sum: summed over each sample's
                        # pixels (P times the gradient; losses.py, docs/training.md)
  lane_weight: 1.0e-2   # lane BCE coefficient (paper)
  traj_weight: 1.0
  force_positive_lanes: true   # training: lanes holding the ground truth always reach the top-k

eval:
  windows: null         # validation windows evaluated after each epoch, evenly spaced (null: all)
  max_samples: 200      # of those, the samples used for the sampler metrics (minFDE, MR)
  miss_threshold: 2.0   # metres

out_dir: runs/default
resume: null            # checkpoint path, or "auto" for out_dir/checkpoint_last.pt when it exists;
                        # restores model, optimizer, schedule and random state (docs/training.md)
init_from: null         # start from these weights (.pt checkpoint or .safetensors) with a fresh
                        # optimizer and schedule (fine-tuning); the model config must match
