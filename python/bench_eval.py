"""TRILIN evaluations per second from Python (make python-bench).

    .venv/bin/python python/bench_eval.py [--n 10000000] [--rounds 7]

cube3.eval on numpy columns (GIL released, all cores), median and range of
the rounds; beside it, the same stimuli through one cube3.eval call per
1000-vector batch (the cost of small batches).
"""

import argparse
import statistics
import time

import numpy as np

import cube3

ap = argparse.ArgumentParser()
ap.add_argument("--n", type=int, default=10_000_000)
ap.add_argument("--rounds", type=int, default=7)
a = ap.parse_args()
u = cube3.Unit("trilin")
rng = np.random.default_rng(1)
ins = {k: rng.integers(0, 1 << u.fields[k][0], a.n, dtype=np.uint64) for k in u.inputs}
small = {k: v[:100_000] for k, v in ins.items()}
big, batched = [], []
for _ in range(a.rounds):
    t = time.perf_counter()
    u.eval(ins)
    big.append(a.n / (time.perf_counter() - t) / 1e6)
    t = time.perf_counter()
    for i in range(0, 100_000, 1000):
        u.eval({k: v[i:i + 1000] for k, v in small.items()})
    batched.append(100_000 / (time.perf_counter() - t) / 1e6)
print(f"{'call':<34} {'M evals/s median':>17} {'range':>14}")
print(f"{'one call of %d' % a.n:<34} {statistics.median(big):>17.1f} {min(big):>6.1f}-{max(big):<6.1f}")
print(f"{'calls of 1000':<34} {statistics.median(batched):>17.1f} {min(batched):>6.1f}-{max(batched):<6.1f}")
