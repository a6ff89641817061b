#!/usr/bin/env python3
"""Example LCM subscriber of the gohome predictions mirror.

The Python types (package gohome_lcm) are generated from lcm_types/gohome_predictions.lcm by
lcm-gen --python at build time into the devel space, which scripts/env.sh puts on PYTHONPATH;
the `lcm` wheel in .venv does the transport.

  python3 scripts/lcm_example_subscriber.py [--url URL] [--channel CH] [--count N] [--timeout S]

Prints one line per message and one per object to stdout; "listening on URL channel CH" goes to
stderr once it is subscribed (tests wait for it). Exit status 0 after --count messages, 1 after
--timeout seconds without one.
"""
import argparse
import sys

import lcm

from gohome_lcm import predictions_t


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--url", default="udpm://239.255.76.67:7667?ttl=0")
    ap.add_argument("--channel", default="GOHOME_PREDICTIONS")
    ap.add_argument("--count", type=int, default=0, help="exit after N messages (0: never)")
    ap.add_argument("--timeout", type=float, default=0.0, help="exit after S seconds of silence")
    args = ap.parse_args()
    lc = lcm.LCM(args.url)
    seen = [0]

    def on_message(channel, data):
        m = predictions_t.decode(data)
        seen[0] += 1
        print(f"{channel} seq {m.seq} t={m.utime / 1e6:.3f} frame {m.frame_id}: {m.num_objects} objects")
        for o in m.objects:
            best = o.trajectories[0] if o.num_trajectories else None
            end = f"ends at ({best.x[-1]:.1f}, {best.y[-1]:.1f}) p={best.probability:.2f}" if best else "-"
            src = f"fallback ({o.fallback_reason})" if o.fallback else "network"
            print(f"  object {o.id} {o.classification}: {o.num_trajectories} modes, {src}, best {end}")
        sys.stdout.flush()

    lc.subscribe(args.channel, on_message)
    print(f"listening on {args.url} channel {args.channel}", file=sys.stderr, flush=True)
    while args.count == 0 or seen[0] < args.count:
        if args.timeout > 0:
            if lc.handle_timeout(int(args.timeout * 1000)) == 0:
                print(f"no message for {args.timeout} s", file=sys.stderr)
                return 1
        else:
            lc.handle()
    return 0


if __name__ == "__main__":
    sys.exit(main())
