#!/usr/bin/env python3
"""Instructions per frame of two cube3 builds: a measure the machine's noise
does not move.

    scripts/instr_ab.py OLD_BIN NEW_BIN [--scene S ...] [--threads 1] [--frames 2]
                        [--prepare] [--cache]

Each build runs `BIN bench --models rtl --threads T --no-prepare` under
valgrind's cachegrind (`--cache-sim=no`, so only instructions are counted)
twice per scene, with 1 and with 1 + F frames; the difference over F is the
instructions one frame executes (and the conditional branches that
cachegrind's simple predictor model mispredicts: a hint, not the CPU's), without the volume's loading and the
process's start. `--prepare` keeps the static volume's prepared copy (made
once, so it cancels out of the difference too). `--cache` also simulates
the caches (`--cache-sim=yes`, cachegrind's model of this machine's L1 data
cache, as it reports it) and adds the L1 data misses, reads and writes, per
frame: a model, exact and repeatable like the count, for a change that
shrinks what the frame keeps in L1 (it runs about twice as long).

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


def instructions(binary, scene, threads, frames, prepare, cache):
    """(instructions, mispredicted conditional branches of cachegrind's
    simple predictor model, L1 data misses or 0 without `cache`) of one
    `bench` run."""
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "cg.out")
        sim = "--cache-sim=yes" if cache else "--cache-sim=no"
        cmd = ["valgrind", "--tool=cachegrind", sim, "--branch-sim=yes",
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
        c = re.search(r"D1\s+misses:\s+([\d,]+)", p.stderr)
        if cache and not c:
            sys.exit(f"instr_ab: no L1 miss count in cachegrind's output:\n{p.stderr[-2000:]}")
        num = lambda x: int(x.group(1).replace(",", "")) if x else 0
        return num(m), num(b), num(c)


def per_frame(binary, scene, threads, frames, prepare, cache):
    one = instructions(binary, scene, threads, 1, prepare, cache)
    more = instructions(binary, scene, threads, 1 + frames, prepare, cache)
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
    ap.add_argument("--cache", action="store_true",
                    help="also simulate the caches and report L1 data misses per frame")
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
    head = (f"{'scene':40} {'OLD M':>9} {'NEW M':>9} {'ratio':>6}   "
            f"{'mispredicted branches OLD M':>27} {'NEW M':>7} {'ratio':>6}")
    if a.cache:
        head += f"   {'L1 data misses OLD M':>20} {'NEW M':>7} {'ratio':>6}"
    print(head)
    for s in scenes:
        (old, ob, oc) = per_frame(a.old, s, a.threads, a.frames, a.prepare, a.cache)
        (new, nb, nc) = per_frame(a.new, s, a.threads, a.frames, a.prepare, a.cache)
        row = (f"{s:40} {old / 1e6:9.1f} {new / 1e6:9.1f} {new / old:6.3f}   "
               f"{ob / 1e6:27.2f} {nb / 1e6:7.2f} {nb / max(ob, 1):6.3f}")
        if a.cache:
            row += f"   {oc / 1e6:20.2f} {nc / 1e6:7.2f} {nc / max(oc, 1):6.3f}"
        print(row, flush=True)


if __name__ == "__main__":
    main()
