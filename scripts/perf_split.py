#!/usr/bin/env python3
"""Split one symbol's perf samples by the functions inlined into it.

The frame's row loop (`shaded_rows_avx2`, `plain_rows_avx2`) is one symbol
with most of the pipeline inlined, so `perf report --sort sym` gives one
number for it. This reads `perf annotate`'s per-instruction shares for the
symbol, maps each address through `addr2line -f -i` to its inline chain and
sums the shares by the innermost function of the chain that is not one of
the small helpers (fixed-point rounding, intrinsics, iterators), or by the
function at a given depth below the symbol.

    CARGO_PROFILE_RELEASE_DEBUG=limited CARGO_TARGET_DIR=/tmp/tgt-dbg \
        cargo build --release -p cube3-cli
    perf record -q -F 6000 -o /tmp/ml.perf /tmp/tgt-dbg/release/cube3 bench \
        --scene out/peers/marschner-lobb-raw.toml --models rtl --threads 1 --frames 20
    scripts/perf_split.py /tmp/ml.perf /tmp/tgt-dbg/release/cube3 shaded_rows_avx2

Shares are of the symbol's samples and of all samples in the recording
(what `perf report --no-children --sort sym` shows the symbol as). Needs
`perf` and `llvm-addr2line` (or binutils' `addr2line`) and a build whose
debug information keeps the inline chains: the release profile's
`line-tables-only` keeps lines but loses most inlined frames, hence
`CARGO_PROFILE_RELEASE_DEBUG=limited` above (its optimized code barely
differs: `size` puts the two builds' text sections within a few bytes).
"""

import argparse
import os
import re
import shutil
import subprocess
import sys
from collections import defaultdict

ADDR2LINE = shutil.which("llvm-addr2line") or "addr2line"

# Functions too small or too generic to name a part of the pipeline: their
# samples go to the nearest caller that is not one of them.
HELPERS = re.compile(
    r"(^core::|^alloc::|^std::|_mm256_|_mm_|::fx::|shift_round|lerp_raw|mask$"
    r"|^<.* as core::|^<core::|^<alloc::|^<usize|^<u32|^<u64|^<i64|::prefetch$)"
)


def annotate(perf_data, symbol):
    """(address, share of the symbol's samples in %) of every sampled
    instruction, the symbol's full name and its sample count."""
    syms = subprocess.run(
        ["perf", "report", "-i", perf_data, "--no-children", "--sort", "sym", "--stdio"],
        capture_output=True, text=True, check=True,
    ).stdout
    total_share, full = None, None
    for line in syms.splitlines():
        m = re.match(r"\s*([\d.]+)%\s+\[\.\]\s+(.*\S)", line)
        if m and symbol in m.group(2):
            total_share, full = float(m.group(1)), m.group(2)
            break
    if full is None:
        sys.exit(f"perf_split: no symbol containing {symbol!r} in {perf_data}")
    out = subprocess.run(
        ["perf", "annotate", "-i", perf_data, "--stdio", "--no-source", "-s", full],
        capture_output=True, text=True, check=True,
    ).stdout
    rows, samples = [], None
    for line in out.splitlines():
        m = re.search(r"\((\d+) samples", line)
        if m and samples is None:
            samples = int(m.group(1))
        m = re.match(r"\s*([\d.]+)\s*:\s*([0-9a-f]+):", line)
        if m and float(m.group(1)) > 0:
            rows.append((int(m.group(2), 16), float(m.group(1))))
    return rows, full, total_share, samples


def chains(binary, addrs):
    """Inline chain (innermost first) of (function, file:line) per address."""
    inp = "".join(f"{a:x}\n" for a in addrs) + "0\n"
    out = subprocess.run(
        [ADDR2LINE, "-f", "-i", "-C", "-a", "-e", binary],
        input=inp, capture_output=True, text=True, check=True,
    ).stdout.splitlines()
    result, cur, i = {}, None, 0
    while i < len(out):
        line = out[i]
        if re.fullmatch(r"0x[0-9a-f]+", line):
            cur = int(line, 16)
            result[cur] = []
            i += 1
            continue
        fn = line
        loc = out[i + 1] if i + 1 < len(out) else "??:0"
        if cur is not None:
            result[cur].append((fn, loc.rsplit("/", 1)[-1]))
        i += 2
    return result


LEGACY = [("$LT$", "<"), ("$GT$", ">"), ("$u20$", " "), ("$u7b$", "{"),
          ("$u7d$", "}"), ("$C$", ","), ("$RF$", "&"), ("$u5b$", "["),
          ("$u5d$", "]"), ("$BP$", "*"), ("$SP$", "@"), ("$u27$", "'"),
          ("$u3b$", ";"), ("$u22$", '"'), ("..", "::")]


def demangle(fn):
    """Rust's legacy mangling, as llvm-addr2line leaves inlined frames."""
    fn = re.sub(r"::h[0-9a-f]{16}$", "", fn)
    for a, b in LEGACY:
        fn = fn.replace(a, b)
    return re.sub(r"(^|::)_<", r"\1<", fn)


def short(fn):
    """A function name without its generic arguments, closures and crate
    path noise (a closure's samples count for the function it is in)."""
    fn = demangle(fn).replace("::_{{closure}}", "").replace("::{{closure}}", "")
    fn = re.sub(r"<impl [^>]*>::", "", fn)
    depth, out = 0, []
    for c in fn:
        if c == "<":
            depth += 1
        elif c == ">":
            depth -= 1
        elif depth == 0:
            out.append(c)
    s = "".join(out).replace("cube3_rtl::", "").replace("cube3_core::", "core::")
    return s


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("perf_data")
    ap.add_argument("binary")
    ap.add_argument("symbol", help="a substring of the symbol's name")
    ap.add_argument("--depth", type=int, default=None,
                    help="group by the function this many inline levels below "
                         "the symbol (1: what the symbol itself inlines) "
                         "instead of the innermost non-helper function")
    ap.add_argument("--top", type=int, default=25)
    ap.add_argument("--lines", action="store_true",
                    help="also show each group's hottest source lines")
    a = ap.parse_args()
    for tool in ("perf", ADDR2LINE):
        if shutil.which(tool) is None:
            sys.exit(f"perf_split: needs {tool}")
    if not os.path.isfile(a.perf_data):
        sys.exit(f"perf_split: no perf data at {a.perf_data}")
    rows, full, total_share, samples = annotate(a.perf_data, a.symbol)
    ch = chains(a.binary, [addr for addr, _ in rows])
    groups, lines = defaultdict(float), defaultdict(lambda: defaultdict(float))
    for addr, pct in rows:
        chain = ch.get(addr, [])
        # Outermost last; drop frames of the symbol itself and above.
        names = [short(f) for f, _ in chain]
        if a.depth is not None:
            idx = len(chain) - 1 - a.depth
            idx = max(0, min(idx, len(chain) - 1)) if chain else 0
            key = names[idx] if chain else "??"
        else:
            key = "??"
            for f, _ in chain:
                if not HELPERS.search(demangle(f)):
                    key = short(f)
                    break
        groups[key] += pct
        if chain:
            lines[key][chain[0][1]] += pct
    scale = (total_share or 100.0) / 100.0
    print(f"{full}: {samples} samples, {total_share}% of the recording")
    print(f"{'function (inlined into it)':60} {'% of symbol':>11} {'% of all':>9}")
    for key, pct in sorted(groups.items(), key=lambda kv: -kv[1])[: a.top]:
        print(f"{key[:60]:60} {pct:11.1f} {pct * scale:9.1f}")
        if a.lines:
            for loc, p in sorted(lines[key].items(), key=lambda kv: -kv[1])[:4]:
                print(f"    {loc:56} {p:11.1f}")


if __name__ == "__main__":
    main()
