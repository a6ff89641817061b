#!/usr/bin/env python3
"""Figures of a soak run (scripts/soak.sh): RSS growth, latency against the period, counts, and a
PNG of RSS and latency over time.

    scripts/soak_report.py PREFIX [--log launch.log] [--warmup 60]

Reads PREFIX.csv and PREFIX.json (scripts/soak_driver); writes PREFIX.png and PREFIX.md and
prints the markdown. RSS growth compares the mean of the last tenth of the run with the mean of
the minute after the warm-up (the first minute sizes the buffers and the lane graphs).
Exit status 1 when the run failed a limit: RSS growth >= 5 %, a crash (the predictor process
gone or a "process has died" line in the log), or no prediction at all.
"""
import argparse
import csv
import json
import sys
from pathlib import Path

import numpy as np

RSS_LIMIT = 0.05


def read_run(prefix: Path):
    """The driver's summary, and its CSV rows as {kind: [(wall_s, value), ...]}."""
    summary = json.loads(prefix.with_suffix(".json").read_text())
    rows = {}
    with open(prefix.with_suffix(".csv")) as f:
        for r in csv.DictReader(f):
            rows.setdefault(r["kind"], []).append((float(r["wall_s"]), float(r["value"])))
    return summary, rows


def rss_growth(rss, warmup, t_end):
    """Mean RSS of the minute after the warm-up, of the last tenth of the run, and the growth."""
    base = rss[(rss[:, 0] >= warmup) & (rss[:, 0] < warmup + 60)][:, 1] if len(rss) else []
    tail = rss[rss[:, 0] >= 0.9 * t_end][:, 1] if len(rss) else []
    growth = float(np.mean(tail) / np.mean(base) - 1) if len(base) and len(tail) else float("nan")
    return base, tail, growth


def figures(summary, arr, base, tail, growth, died):
    """The report's markdown lines."""
    period_ms = 1000.0 / float(summary["rate_hz"])
    t_end = float(summary["duration_s"])
    lat = arr.get("latency_ms", np.zeros((0, 2)))[:, 1]
    proc = arr.get("processing_ms", np.zeros((0, 2)))[:, 1]
    inside = arr.get("nodelet_latency_ms", np.zeros((0, 2)))[:, 1]

    def pct(a, q):
        return f"{np.percentile(a, q):.1f}" if len(a) else "n/a"

    diag = summary.get("last_diagnostics", {})
    stored = diag.get("values", {}).get("tracks stored, not predicted (total)")
    lines = [
        f"Soak run: {t_end / 60:.1f} min at {summary['rate_hz']:.0f} Hz; "
        + "; ".join(f"{r['name']}: {r['copies']} copies, {r['mean_objects']:.0f} objects per message"
                    for r in summary["recordings"]),
        "",
        "| figure | value |",
        "|---|---:|",
        f"| resident memory after the warm-up / at the end [MiB] | {np.mean(base):.1f} / {np.mean(tail):.1f} |"
        if len(base) and len(tail) else "| resident memory | n/a |",
        f"| RSS growth (limit {RSS_LIMIT:.0%}) | {growth:+.2%} |",
        f"| end-to-end latency p50 / p90 / p99 / max [ms] (period {period_ms:.0f} ms) | "
        f"{pct(lat, 50)} / {pct(lat, 90)} / {pct(lat, 99)} / {pct(lat, 100)} |",
        f"| answers later than the period | {np.mean(lat > period_ms):.1%} |" if len(lat) else "| answers later than the period | n/a |",
        f"| inside the nodelet, tracks received to predictions published, p50 / p90 / p99 / max [ms] | "
        f"{pct(inside, 50)} / {pct(inside, 90)} / {pct(inside, 99)} / {pct(inside, 100)} |",
        f"| processing time per cycle p50 / p99 [ms] | {pct(proc, 50)} / {pct(proc, 99)} |",
        f"| tracks messages sent / answered / not answered | {summary['sent']} / {summary['answered']} / "
        f"{summary.get('unanswered', summary['sent'] - summary['answered'])} |",
    ]
    if stored is not None:  # the nodelet's own count: stored in the histories, a newer one predicted
        lines.append(f"| of those not answered: stored, a newer one predicted (nodelet's count) | {stored} |")
    lines += [
        f"| of which sent during TF gaps | {summary['tf_gap_messages']} |",
        f"| bad messages sent / answered without their bad objects | {summary['bad_sent']} / "
        f"{summary.get('bad_answered', 0)} |",
        f"| map swaps | {summary['map_swaps']} |",
        f"| crashes (process died / predictor gone) | {died} / {0 if summary.get('predictor_alive') else 1} |",
    ]
    if diag:
        lines += ["", f"Last /diagnostics status of `{diag.get('name')}`: level {diag.get('level')}, "
                  f"\"{diag.get('message')}\"", ""]
        lines += [f"- {k}: {v}" for k, v in diag.get("values", {}).items()]
    return lines


def plot(path, rss, arr, rows, period_ms):
    """RSS over time above; the latencies, the period and the run's events below."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    if len(rss):
        ax1.plot(rss[:, 0] / 60, rss[:, 1], lw=1)
    ax1.set_ylabel("predictor RSS [MiB]")
    ax1.grid(alpha=0.3)
    if "latency_ms" in arr:
        lt = arr["latency_ms"]
        ax2.plot(lt[:, 0] / 60, lt[:, 1], ".", ms=1.5, alpha=0.4, label="end-to-end latency")
    if "nodelet_latency_ms" in arr:
        lt = arr["nodelet_latency_ms"]
        ax2.plot(lt[:, 0] / 60, lt[:, 1], ".", ms=1.5, alpha=0.4, label="received to published (nodelet)")
    ax2.axhline(period_ms, color="k", lw=0.8, ls="--", label=f"period {period_ms:.0f} ms")
    for kind, color in (("map_swap", "tab:green"), ("tf_gap", "tab:orange"), ("bad_burst", "tab:red")):
        for t, _ in rows.get(kind, []):
            ax2.axvline(t / 60, color=color, lw=0.5, alpha=0.5)
    ax2.set_yscale("log")
    ax2.set_ylabel("latency [ms]")
    ax2.set_xlabel("minutes (green: map swap, orange: TF gap, red: bad burst)")
    ax2.legend(loc="upper right", fontsize=8)
    ax2.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("prefix")
    ap.add_argument("--log", type=Path, help="the roslaunch log, searched for crashes")
    ap.add_argument("--warmup", type=float, default=60.0, help="seconds before the RSS baseline (default 60)")
    args = ap.parse_args(argv)
    prefix = Path(args.prefix)
    summary, rows = read_run(prefix)
    arr = {k: np.array(v) for k, v in rows.items()}
    rss = arr.get("rss_mib", np.zeros((0, 2)))
    base, tail, growth = rss_growth(rss, args.warmup, float(summary["duration_s"]))
    died = 0
    if args.log and args.log.exists():
        died = sum("process has died" in line for line in args.log.read_text(errors="replace").splitlines())
    crashed = died > 0 or not summary.get("predictor_alive", False) or summary.get("predictor_gone", 0)
    text = "\n".join(figures(summary, arr, base, tail, growth, died)) + "\n"
    prefix.with_suffix(".md").write_text(text)
    print(text)
    plot(prefix.with_suffix(".png"), rss, arr, rows, 1000.0 / float(summary["rate_hz"]))
    lat = arr.get("latency_ms", np.zeros((0, 2)))
    failed = crashed or not len(lat) or not growth < RSS_LIMIT
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
