"""Run the cocotb test of every unit (make cocotb): each unit at its
default parameters and at the pipeline depths given, under Icarus.

    .venv/bin/python python/tests/run_cocotb.py --cube3 target/release/cube3 --out out/cocotb

For each run, ``cube3 harness`` writes the unit's Verilog, its pipelined
wrapper and tables; cocotb's runner builds the wrapper at STAGES and runs
cocotb_unit.py against it. Prints a table and ``N passed, M failed``;
writes a JUnit XML of all runs (--junit). With --expect-fail, every run
must fail (a deliberately broken DUT: --break-param NAME=VALUE).
"""

import argparse
import os
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

from cocotb_tools.runner import get_results, get_runner

import cube3

HERE = Path(__file__).resolve().parent


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cube3", default="target/release/cube3", help="the cube3 binary")
    ap.add_argument("--out", default="out/cocotb", help="build directory")
    ap.add_argument("--units", default="", help="comma separated (default: every unit)")
    ap.add_argument("--stages", default="0,3", help="pipeline depths, comma separated")
    ap.add_argument("--count", type=int, default=2000, help="random stimuli per run")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--params", default="", help="JSON params (with one unit)")
    ap.add_argument("--break-param", action="append", default=[], help="NAME=VALUE of the DUT only")
    ap.add_argument("--expect-fail", action="store_true", help="every run must fail")
    ap.add_argument("--junit", default="", help="write a JUnit XML of all runs")
    a = ap.parse_args()
    if a.count < 1:
        sys.exit("run_cocotb: --count must be >= 1")
    units = [u for u in a.units.split(",") if u] or cube3.units()
    for u in units:
        if u not in cube3.units():
            sys.exit(f"run_cocotb: unknown unit {u!r}; units are {', '.join(cube3.units())}")
    try:
        stages = [int(s) for s in a.stages.split(",") if s]
    except ValueError:
        sys.exit(f"run_cocotb: --stages {a.stages!r}: expected comma-separated integers")
    out = Path(a.out).resolve()
    runner = get_runner("icarus")
    rows, cases = [], []
    for unit in units:
        for s in stages:
            name = f"{unit}_s{s}"
            d = out / name
            cmd = [a.cube3, "harness", "--unit", unit, "--stages", str(s), "--out", str(d)]
            if a.params:
                cmd += ["--params", a.params]
            for b in a.break_param:
                cmd += ["--break-param", b]
            r = subprocess.run(cmd, capture_output=True, text=True)
            if r.returncode != 0:
                sys.exit(f"run_cocotb: {' '.join(cmd)} failed:\n{r.stdout}{r.stderr}")
            srcs = [d / l for l in (d / "sources.f").read_text().split() if l.endswith(".v")]
            t0 = time.time()
            runner.build(
                sources=srcs,
                hdl_toplevel=f"{unit}_pipe",
                parameters={"STAGES": s},
                build_dir=d / "sim_build",
                always=True,
                log_file=d / "build.log",
            )
            u = cube3.Unit(unit, a.params or None)
            env = {
                "C3_UNIT": unit,
                "C3_PARAMS": u._u.params_json,
                "C3_COUNT": str(a.count),
                "C3_SEED": str(a.seed + len(rows)),
                "C3_STAGES": str(s),
                "PYTHONPATH": os.pathsep.join([str(HERE), os.environ.get("PYTHONPATH", "")]),
            }
            xml = d / "results.xml"
            runner.test(
                test_module="cocotb_unit",
                hdl_toplevel=f"{unit}_pipe",
                build_dir=d / "sim_build",
                test_dir=d,
                extra_env=env,
                results_xml=str(xml),
                log_file=d / "test.log",
            )
            ntests, nfail = get_results(xml)
            ok = ntests == 1 and nfail == 0
            log = (d / "test.log").read_text(errors="replace")
            mism = [l for l in log.splitlines() if "MISMATCH" in l][:5]
            rows.append((unit, s, ok, time.time() - t0, mism))
            cases.append((unit, name, time.time() - t0, None if ok else "\n".join(mism) or "failed"))
    print(f"{'unit':<16} {'stages':>6}  result")
    bad = 0
    for unit, s, ok, secs, mism in rows:
        good = ok != a.expect_fail
        bad += not good
        for l in mism[:3]:
            print("   ", l.strip())
        verdict = ("failed, as it must" if a.expect_fail else "FAIL") if not ok else (
            "ok" if not a.expect_fail else "PASSED, but the DUT is broken")
        print(f"{unit:<16} {s:>6}  {verdict} ({secs:.1f} s)")
    if a.junit:
        root = ET.Element("testsuites")
        suite = ET.SubElement(root, "testsuite", name="cube3 cocotb", tests=str(len(cases)),
                              failures=str(bad))
        for unit, name, secs, fail in cases:
            tc = ET.SubElement(suite, "testcase", classname=f"cocotb.{unit}", name=name,
                               time=f"{secs:.3f}")
            if (fail is not None) != a.expect_fail:
                ET.SubElement(tc, "failure", message="unexpected result").text = fail or ""
        Path(a.junit).parent.mkdir(parents=True, exist_ok=True)
        ET.ElementTree(root).write(a.junit, encoding="unicode", xml_declaration=True)
    print(f"cocotb: {len(rows) - bad} passed, {bad} failed")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
