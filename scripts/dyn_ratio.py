#!/usr/bin/env python3
"""A dynamic frame's time over a static one's, per build, in one run.

    scripts/dyn_ratio.py SCENE BIN [BIN ...] [--threads 2] [--rounds 8] [--frames 9]

Each round runs, for every build in turn (the order alternating from round
to round), `BIN bench --scene SCENE --models rtl --json` once static and
once `--dynamic` (a new volume every frame, its arrival excluded). A
round's figure is the median over its frames; the ratio dynamic / static
is taken within the round, seconds apart, so the machine's drift from
minute to minute falls on both sides of it. Prints, per build, the median
static and dynamic ms and the median and range of the per-round ratios
(issue 19's target: at most 1.2).
"""

import argparse
import json
import statistics
import subprocess
import sys


def frame_ms(binary, scene, threads, frames, dynamic):
    cmd = [binary, "bench", "--scene", scene, "--models", "rtl", "--threads",
           str(threads), "--frames", str(frames), "--json"]
    if dynamic:
        cmd.append("--dynamic")
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return statistics.median(json.loads(out)["models"][0]["frames_ms"])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene")
    ap.add_argument("bins", nargs="+")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=8)
    ap.add_argument("--frames", type=int, default=9)
    a = ap.parse_args()
    runs = {b: [] for b in a.bins}
    for r in range(a.rounds):
        for b in (a.bins if r % 2 == 0 else a.bins[::-1]):
            s = frame_ms(b, a.scene, a.threads, a.frames, False)
            d = frame_ms(b, a.scene, a.threads, a.frames, True)
            runs[b].append((s, d))
        print(f"round {r + 1}/{a.rounds} done", file=sys.stderr)
    print(f"{a.scene}: {a.rounds} rounds x {a.frames} frames, {a.threads} threads; "
          "ratio = dynamic / static per round")
    print(f"{'build':40} {'static ms':>10} {'dynamic ms':>11} {'ratio':>6} {'range':>13}")
    for b, v in runs.items():
        ratios = sorted(d / s for s, d in v)
        print(f"{b:40} {statistics.median(s for s, _ in v):10.1f} "
              f"{statistics.median(d for _, d in v):11.1f} {statistics.median(ratios):6.3f} "
              f"{ratios[0]:6.3f}-{ratios[-1]:.3f}")


if __name__ == "__main__":
    main()
