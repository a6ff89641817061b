"""Training throughput (samples/s) of the ways this project can train, on the same windows.

    python bench/train_throughput.py [--steps 30] [--locations L1 L2 | --all] [--only NAME ...]

Variants (batch 32, default model config, the INTERACTION training files of --locations, or with
--all the whole training split, INTERACTION, CommonRoad and ScenarioNet, as the bundled model
trains on it):
  before       the path before the feature cache: windows featurized into memory, the raster
               cells of every lane computed per item (DataLoader worker) and collated
  cache        feature cache (memory-mapped), cells of the top-k lanes only, 1 process, 1 thread
  cache_2thr   the same with 2 intra-op threads
  ddp2         feature cache, 2 processes (torchrun, gloo), 1 thread each: both cores
  ddp2_laneframe  the same with model.lane_frame=lane (each distinct lane piece of a batch
               encoded once, in its own frame; docs/architecture.md)
Each variant runs --steps optimizer steps after 3 warm-up steps; the time is the wall clock of those
steps. The machine's CPU is printed first. The numbers go to docs/training.md ("Training speed");
time nothing else while this runs.
Also --profile: where one step's time goes (data, cells, rank, rasters + loss, backward, Adam).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def cpu_name() -> str:
    with open("/proc/cpuinfo") as f:
        info = f.read()
    model = next((l.split(":", 1)[1].strip() for l in info.splitlines() if l.startswith("model name")), "?")
    flags = next((l.split(":", 1)[1].split() for l in info.splitlines() if l.startswith("flags")), [])
    isa = "avx512f" if "avx512f" in flags else ("avx2" if "avx2" in flags else "no avx2")
    return f"{model}, {os.cpu_count()} cores, {isa}"


def data_spec(args) -> str:
    return "splits:train" if args.all else f"splits:train,parts=interaction,locations={'+'.join(args.locations)}"


def common(args, out_dir, cache_dir):
    return [f"data={data_spec(args)}", "val_data=null",
            f"samples.cache_dir={cache_dir}", "train.batch_size=32", "train.progress=false",
            "train.checkpoint_minutes=0", f"out_dir={out_dir}", "train.epochs=1",
            f"train.max_steps={args.steps + 3}"]


def timed_run(cfg_args, nproc=1):
    """Runs gohome-train in a subprocess and returns its step times from a timing hook."""
    env = dict(os.environ, GOHOME_STEP_TIMES="1")
    cmd = ([sys.executable, "-m", "torch.distributed.run", "--standalone", f"--nproc_per_node={nproc}",
            "-m", "gohome_training.train"] if nproc > 1 else [sys.executable, "-m", "gohome_training.train"])
    out = subprocess.run(cmd + cfg_args, env=env, capture_output=True, text=True, cwd=ROOT / "training")
    if out.returncode != 0:
        raise RuntimeError(out.stderr[-3000:])
    times = [float(l.split()[1]) for l in out.stderr.splitlines() if l.startswith("step_time ")]
    return times


def before_variant(args, workdir):
    """The former path, in this process: SampleDataset with every lane's cells, one worker."""
    import torch
    from gohome_training.featurizer import model_config
    from gohome_training.data import SampleDataset, enumerate_samples
    from gohome_training.datasets.splits import load_split
    from gohome_training.train import load_config, run
    torch.set_num_threads(1)
    mcfg = model_config({})
    scs = (load_split("train") if args.all else
           load_split("train", parts=("interaction",), locations=args.locations))
    samples = enumerate_samples(scs, mcfg, stride=10)
    rng = __import__("numpy").random.default_rng(0)
    samples = [samples[i] for i in rng.choice(len(samples), size=min(len(samples), 32 * (args.steps + 3) * 2),
                                              replace=False)]
    ds = SampleDataset(samples, mcfg, with_cells=True).prepare()
    cfg = load_config(None, common(args, workdir / "before", workdir / "cache") + ["train.num_workers=1",
                                                                                   "train.threads=1"])
    os.environ["GOHOME_STEP_TIMES"] = "1"
    import io
    import contextlib
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        run(cfg, datasets=(ds, None))
    return [float(l.split()[1]) for l in err.getvalue().splitlines() if l.startswith("step_time ")]


def summarize(name, times, batch, nproc):
    t = times[3:]
    sps = batch * nproc * len(t) / sum(t)
    return dict(variant=name, steps=len(t), seconds_per_step=sum(t) / len(t), samples_per_s=sps)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--locations", nargs="+", default=["DR_USA_Roundabout_SR"])
    ap.add_argument("--all", action="store_true", help="the whole training split (overrides --locations)")
    ap.add_argument("--only", nargs="*", default=None)
    ap.add_argument("--cache-dir", default=None, help="feature cache (default: a temporary folder)")
    args = ap.parse_args()
    print(f"machine: {cpu_name()}; data: {data_spec(args)}")
    with tempfile.TemporaryDirectory() as tmp:
        workdir = Path(tmp)
        cache = Path(args.cache_dir) if args.cache_dir else workdir / "cache"
        variants = {
            "before": lambda: (before_variant(args, workdir), 1),
            "cache": lambda: (timed_run(common(args, workdir / "c1", cache) + ["train.num_workers=0", "train.threads=1"]), 1),
            "cache_worker": lambda: (timed_run(common(args, workdir / "c1w", cache) + ["train.num_workers=1", "train.threads=1"]), 1),
            "cache_2thr": lambda: (timed_run(common(args, workdir / "c2", cache) + ["train.num_workers=0", "train.threads=2"]), 1),
            "ddp2": lambda: (timed_run(common(args, workdir / "d2", cache) + ["train.num_workers=0", "train.threads=1"], 2), 2),
            "ddp2_laneframe": lambda: (timed_run(common(args, workdir / "d2l", cache) + [
                "train.num_workers=0", "train.threads=1", "model.lane_frame=lane"], 2), 2),
        }
        results = []
        for name, fn in variants.items():
            if args.only and name not in args.only:
                continue
            times, nproc = fn()
            r = summarize(name, times, 32, nproc)
            results.append(r)
            print(json.dumps(r), flush=True)
    base = next((r for r in results if r["variant"] == "before"), None)
    print("| variant | s/step | samples/s | vs before |")
    print("|---|---|---|---|")
    for r in results:
        ratio = f"{r['samples_per_s'] / base['samples_per_s']:.2f}x" if base else "-"
        print(f"| {r['variant']} | {r['seconds_per_step']:.3f} | {r['samples_per_s']:.1f} | {ratio} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
