"""cocotb test of one unit's pipelined reference Verilog (<unit>_pipe from
``cube3 harness``) with cube3.eval as the scoreboard.

Random stimulus, biased to field extremes, is drawn here (numpy, seeded);
stimuli outside the unit's domain are replaced by the model's
constrained-random generator. in_valid has random bubbles. Every output
with out_valid is compared, in order, with the model's answer: by valid,
not by cycle, so any pipeline depth passes. Environment: C3_UNIT,
C3_PARAMS (JSON), C3_COUNT, C3_SEED, C3_STAGES.
"""

import json
import os
from collections import deque

import cocotb
import numpy as np
from cocotb.clock import Clock
from cocotb.triggers import ClockCycles, FallingEdge

import cube3


def stimuli(u, n, seed):
    rng = np.random.default_rng(seed)
    cols = {}
    for k in u.inputs:
        w = u.fields[k][0]
        mx = (1 << w) - 1
        uni = rng.integers(0, mx, n, dtype=np.uint64, endpoint=True)
        pick = rng.integers(0, 8, n)
        special = np.array([0, mx, 1 & mx, mx >> 1], dtype=np.uint64)
        cols[k] = np.where(pick < 4, special[np.minimum(pick, 3)], uni)
    ok = u.valid(cols)
    own = int(ok.sum())
    if own < n:
        alt = u.random(n, seed=seed)
        for k in u.inputs:
            cols[k] = np.where(ok, cols[k], alt[k])
    return cols, own


@cocotb.test()
async def random_stimulus_by_valid(dut):
    unit = os.environ["C3_UNIT"]
    params = json.loads(os.environ.get("C3_PARAMS") or "{}")
    n = int(os.environ.get("C3_COUNT", "2000"))
    seed = int(os.environ.get("C3_SEED", "1"))
    u = cube3.Unit(unit, params)
    cols, own = stimuli(u, n, seed)
    expected = u.pack(u.eval(cols), "outputs")  # the scoreboard, all at once
    words = u.pack(cols, "inputs")
    rng = np.random.default_rng(seed + 1)
    bubbles = rng.integers(0, 8, 2 * n + 16) == 0

    cocotb.start_soon(Clock(dut.clk, 10, unit="ns").start())
    dut.rst.value = 1
    dut.in_valid.value = 0
    dut.in_word.value = 0
    await ClockCycles(dut.clk, 2)
    await FallingEdge(dut.clk)
    dut.rst.value = 0

    pending = deque()
    passed = failed = 0
    sent = cycle = 0
    idle = 0
    stages = int(os.environ.get("C3_STAGES", "0"))
    while sent < n or pending:
        await FallingEdge(dut.clk)
        # Sample what the DUT shows this cycle, then drive the next input.
        if int(dut.out_valid.value) == 1:
            got = dut.out_word.value
            if not pending:
                failed += 1
                dut._log.error("%s: an output with no input pending", unit)
            else:
                i, want = pending.popleft()
                if not got.is_resolvable or got.to_unsigned() != want:
                    failed += 1
                    if failed <= 10:
                        dut._log.error(
                            "MISMATCH %s vector %d: stim=%x | expected=%x got=%s",
                            unit, i, words[i], want,
                            f"{got.to_unsigned():x}" if got.is_resolvable else str(got))
                else:
                    passed += 1
        if sent < n and not bubbles[cycle % len(bubbles)]:
            dut.in_word.value = words[sent]
            dut.in_valid.value = 1
            pending.append((sent, expected[sent]))
            sent += 1
        else:
            dut.in_valid.value = 0
            if sent >= n:
                idle += 1
                if idle > stages + 4:
                    break
        cycle += 1
    if pending:
        failed += len(pending)
        dut._log.error("%s: %d outputs never arrived", unit, len(pending))
    dut._log.info("%s: %d stimuli drawn by the testbench, %d by the model's generator",
                  unit, own, n - own)
    dut._log.info("%d passed, %d failed", passed, failed)
    assert failed == 0, f"{unit}: {failed} of {n} outputs mismatch"
    assert passed == n
