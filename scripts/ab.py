#!/usr/bin/env python3
"""Side-by-side speed of two cube3 builds, interleaved in one run.

    scripts/ab.py OLD_BIN NEW_BIN [--scene S ...] [--models rtl] [--threads 2]
                  [--new-threads T] [--rounds 7] [--frames 5] [-- extra bench args]

Each round runs `BIN bench --json` once per build, alternating which goes
first, on every scene. A round's figure is the median over its frames; the
table shows, per scene and model, each build's median over rounds and the
median and range of the per-round ratios NEW / OLD (< 1: NEW is faster).
The machine varies by ±25 % minute to minute, which falls on both builds
of a round alike; the ratio is the number to read, not the milliseconds.
With --new-threads, NEW runs at that thread count (the same binary twice
measures thread scaling: OLD / NEW time is the speed-up).
"""

import argparse
import json
import statistics
import subprocess
import sys


def bench(binary, scene, models, threads, frames, extra):
    cmd = [binary, "bench", "--models", models, "--threads", str(threads),
           "--frames", str(frames), "--json"] + extra
    if scene != "builtin":
        cmd += ["--scene", scene]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    rep = json.loads(out)
    return {m["model"]: statistics.median(m["frames_ms"]) for m in rep["models"]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--scene", action="append", default=[],
                    help="scene file (repeatable); 'builtin' for the default scene")
    ap.add_argument("--models", default="rtl")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--new-threads", type=int, default=None,
                    help="NEW's thread count (default: --threads)")
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("extra", nargs="*", help="more `cube3 bench` arguments (after --)")
    a = ap.parse_args()
    scenes = a.scene or ["builtin"]
    threads = {"old": a.threads, "new": a.new_threads or a.threads}
    runs = {}  # (scene, model) -> {"old": [...], "new": [...]}
    for r in range(a.rounds):
        order = [("old", a.old), ("new", a.new)]
        if r % 2:
            order.reverse()
        for scene in scenes:
            for tag, binary in order:
                for model, ms in bench(binary, scene, a.models, threads[tag],
                                       a.frames, a.extra).items():
                    runs.setdefault((scene, model), {"old": [], "new": []})[tag].append(ms)
        print(f"round {r + 1}/{a.rounds} done", file=sys.stderr)
    print(f"{a.rounds} rounds x {a.frames} frames, threads OLD {threads['old']} NEW "
          f"{threads['new']}; ratio = NEW / OLD per round (< 1: NEW faster)")
    print(f"{'scene':40} {'model':10} {'OLD ms':>8} {'NEW ms':>8} "
          f"{'ratio':>6} {'range':>13}")
    for (scene, model), v in runs.items():
        ratios = sorted(n / o for o, n in zip(v["old"], v["new"]))
        print(f"{scene:40} {model:10} {statistics.median(v['old']):8.1f} "
              f"{statistics.median(v['new']):8.1f} {statistics.median(ratios):6.3f} "
              f"{ratios[0]:6.3f}-{ratios[-1]:.3f}")


if __name__ == "__main__":
    main()
