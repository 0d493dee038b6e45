#!/usr/bin/env python3
"""Instructions per frame of two cube3 builds: a measure the machine's noise
does not move.

    scripts/instr_ab.py OLD_BIN NEW_BIN [--scene S ...] [--threads 1] [--frames 2]

Each build runs `BIN bench --models rtl --threads T --no-prepare` under
valgrind's cachegrind (`--cache-sim=no`, so only instructions are counted)
twice per scene, with 1 and with 1 + F frames; the difference over F is the
instructions one frame executes (and the conditional branches that
cachegrind's simple predictor model mispredicts: a hint, not the CPU's), without the volume's loading and the
process's start. `--prepare` keeps the static volume's prepared copy (made
once, so it cancels out of the difference too).

Wall time on this kind of machine varies by ±25 % minute to minute and
more; an instruction count is exact and repeatable (the same seed and scene
execute the same instructions), so a change that removes work shows here
even when `scripts/ab.py` cannot tell it from noise. It is not a time: a
frame bound by memory or by a chain of dependent operations can run no
faster with fewer instructions, which is why both are reported. Needs
`valgrind` (Debian's package); a 256³ frame takes a few seconds under it.
"""

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile


def instructions(binary, scene, threads, frames, prepare):
    """(instructions, mispredicted conditional branches of cachegrind's
    simple predictor model) of one `bench` run."""
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "cg.out")
        cmd = ["valgrind", "--tool=cachegrind", "--cache-sim=no", "--branch-sim=yes",
               f"--cachegrind-out-file={out}", binary, "bench", "--models", "rtl",
               "--threads", str(threads), "--frames", str(frames)]
        if not prepare:
            cmd.append("--no-prepare")
        if scene != "builtin":
            cmd += ["--scene", scene]
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            sys.exit(f"instr_ab: {' '.join(cmd)} failed:\n{p.stderr[-2000:]}")
        m = re.search(r"I\s+refs:\s+([\d,]+)", p.stderr)
        if not m:
            sys.exit(f"instr_ab: no instruction count in cachegrind's output:\n{p.stderr[-2000:]}")
        b = re.search(r"Mispredicts:\s+([\d,]+)", p.stderr)
        return int(m.group(1).replace(",", "")), int(b.group(1).replace(",", "")) if b else 0


def per_frame(binary, scene, threads, frames, prepare):
    one = instructions(binary, scene, threads, 1, prepare)
    more = instructions(binary, scene, threads, 1 + frames, prepare)
    return [(m - o) / frames for m, o in zip(more, one)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--scene", action="append", default=[])
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--frames", type=int, default=2)
    ap.add_argument("--prepare", action="store_true",
                    help="static frames read the prepared copy (default: --no-prepare)")
    a = ap.parse_args()
    if a.frames < 1:
        sys.exit("instr_ab: --frames must be at least 1")
    if shutil.which("valgrind") is None:
        sys.exit("instr_ab: needs valgrind (apt-get install valgrind)")
    for b in (a.old, a.new):
        if not (os.path.isfile(b) and os.access(b, os.X_OK)):
            sys.exit(f"instr_ab: {b} is not an executable cube3 build")
    scenes = a.scene or ["builtin"]
    print(f"instructions per frame (cachegrind), {a.threads} threads, "
          f"{'prepared' if a.prepare else 'no-prepare'}; ratio = NEW / OLD")
    print(f"{'scene':40} {'OLD M':>9} {'NEW M':>9} {'ratio':>6}   "
          f"{'mispredicted branches OLD M':>27} {'NEW M':>7} {'ratio':>6}")
    for s in scenes:
        (old, ob) = per_frame(a.old, s, a.threads, a.frames, a.prepare)
        (new, nb) = per_frame(a.new, s, a.threads, a.frames, a.prepare)
        print(f"{s:40} {old / 1e6:9.1f} {new / 1e6:9.1f} {new / old:6.3f}   "
              f"{ob / 1e6:27.2f} {nb / 1e6:7.2f} {nb / max(ob, 1):6.3f}", flush=True)


if __name__ == "__main__":
    main()
