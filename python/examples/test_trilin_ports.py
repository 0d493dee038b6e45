"""The smallest cocotb scoreboard with cube3 (docs/testbench.md): TRILIN's
combinational reference Verilog, one port per field, checked against
cube3.eval on 1000 constrained-random stimuli.

    .venv/bin/python python/examples/test_trilin_ports.py   # builds and runs it
"""

import cocotb
from cocotb.triggers import Timer

import cube3


@cocotb.test()
async def trilin_matches_the_model(dut):
    u = cube3.Unit("trilin")                  # the defaults: V=16, W=8, G=4, half-up
    stim = u.random(1000, seed=1)             # dict: port name -> uint64 array
    want = u.eval(stim)["sample"]             # the scoreboard, all at once
    for i in range(len(want)):
        for k in u.inputs:
            getattr(dut, k).value = int(stim[k][i])
        await Timer(1, unit="ns")
        assert int(dut.sample.value) == int(want[i]), f"vector {i}"


if __name__ == "__main__":
    import subprocess
    import sys
    from pathlib import Path

    from cocotb_tools.runner import get_results, get_runner

    here = Path(__file__).resolve().parent
    root = here.parents[1]
    out = root / "out" / "cocotb-example"
    subprocess.run([str(root / "target/release/cube3"), "harness", "--unit", "trilin",
                    "--out", str(out)], check=True, capture_output=True)
    r = get_runner("icarus")
    r.build(sources=[out / f for f in ("c3_round.v", "c3_lerp.v", "trilin.v")],
            hdl_toplevel="trilin", build_dir=out / "sim_build", always=True)
    xml = r.test(test_module="test_trilin_ports", hdl_toplevel="trilin",
                 build_dir=out / "sim_build", test_dir=out, results_xml=str(out / "results.xml"),
                 extra_env={"PYTHONPATH": str(here)})
    n, failed = get_results(xml)
    print(f"{n - failed} passed, {failed} failed")
    sys.exit(1 if failed or n == 0 else 0)
