"""cosim.swarm.minimize against pymoo's NSGA-II on ZDT1, and what calling a Python
function costs per batch.

    python examples/python/bench_swarm.py [--evals 25000] [--population 100] [--seeds 3]

Needs the cosim package and pymoo (`pip install pymoo`). In one process, per seed:

1. cosim's DP-DZIA-PSO on the Rust ZDT1 (no Python in the loop): the baseline;
2. the same swarm through `cosim.swarm.minimize` on a numpy ZDT1 with the Rust problem's
   arithmetic (so it takes the same path, front for front), timing the function's own
   calls; the overhead per batch is (2's wall time - its time in f - 1's) / batches, the
   best of three runs of each;
3. pymoo's NSGA-II with the same population and budget on the same numpy ZDT1.

Prints wall times, their ratios, and the normalised hypervolume of each front (reference
(1.1, 1.1); ZDT1's true front has ideal (0, 0) and nadir (1, 1)): Rust's ZDT1, cosim on the
vectorised numpy ZDT1 (pairwise sums: other last digits, another path), and pymoo's. It
also times the call alone: the adapter around f on a batch of `population` points, as
a run calls it, 20 000 times.
"""

import argparse
import os
import time

# numpy's OpenBLAS threads spin between calls and take the other core from the swarm: one
# thread, as for any timing on a small machine.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import cosim.swarm  # noqa: E402
from cosim import _native  # noqa: E402

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--evals", type=int, default=25_000)
parser.add_argument("--population", type=int, default=100)
parser.add_argument("--seeds", type=int, default=3)
parser.add_argument("--dim", type=int, default=30)
args = parser.parse_args()

spent = [0.0]


def zdt1(x):
    t = time.perf_counter()
    g = 1.0 + 9.0 * x[:, 1:].sum(axis=1) / (x.shape[1] - 1)
    out = np.column_stack([x[:, 0], g * (1.0 - np.sqrt(x[:, 0] / g))])
    spent[0] += time.perf_counter() - t
    return out


def zdt1_exact(x):
    """ZDT1 with the Rust test problem's arithmetic (its sum left to right): the swarm
    then takes the Rust run's path exactly, so the two runs differ only by Python."""
    t = time.perf_counter()
    n = x.shape[1]
    s = x[:, 1].copy()
    for j in range(2, n):
        s += x[:, j]
    g = 1.0 + 9.0 * s / (n - 1)
    out = np.column_stack([x[:, 0], g * (1.0 - np.sqrt(x[:, 0] / g))])
    spent[0] += time.perf_counter() - t
    return out


def hv(front):
    return _native.hypervolume([tuple(map(float, p)) for p in front], (1.1, 1.1), (0.0, 0.0), (1.0, 1.0))


# The overhead alone: the adapter called on a batch of `population` points, as a run
# calls it, f's own time taken out.
reps = 20_000
spent[0] = 0.0
total = _native.time_batches(cosim.swarm._adapter(zdt1, 2), args.population, args.dim, 2, reps)
micro_us = (total - spent[0]) / reps * 1e6
f_us = spent[0] / reps * 1e6

rows = []
for seed in range(1, args.seeds + 1):
    # The best of three of each run: the machine's noise is larger than the difference.
    rust_s = min(
        _native.run_test_problem("zdt1", "dp-dzia-pso", seed, args.evals, args.population, args.dim)[0]
        for _ in range(3)
    )
    _, batches, rust_front = _native.run_test_problem(
        "zdt1", "dp-dzia-pso", seed, args.evals, args.population, args.dim
    )
    rust_front = np.frombuffer(rust_front).reshape(-1, 2)

    best = None
    for _ in range(3):
        spent[0] = 0.0
        t = time.perf_counter()
        r = cosim.swarm.minimize(zdt1_exact, [(0.0, 1.0)] * args.dim, objectives=2, algorithm="dp-dzia-pso",
                                 seed=seed, evals=args.evals, population=args.population)
        total = time.perf_counter() - t
        if best is None or total - spent[0] < best[0] - best[1]:
            best = (total, spent[0])
    py_s, in_f = best
    assert r.front_f.tobytes() == rust_front.tobytes(), "the Python run left the Rust run's path"
    py_batches = len(r.history)
    assert py_batches == batches

    try:
        from pymoo.algorithms.moo.nsga2 import NSGA2
        from pymoo.core.problem import Problem
        from pymoo.optimize import minimize as pymoo_minimize

        class ZDT1(Problem):
            def __init__(self):
                super().__init__(n_var=args.dim, n_obj=2, xl=0.0, xu=1.0)

            def _evaluate(self, x, out, *a, **k):
                out["F"] = zdt1(x)

        t = time.perf_counter()
        res = pymoo_minimize(ZDT1(), NSGA2(pop_size=args.population), ("n_eval", args.evals), seed=seed,
                             verbose=False)
        pymoo_s = time.perf_counter() - t
        pymoo_hv = hv(res.F)
    except ImportError:
        pymoo_s, pymoo_hv = float("nan"), float("nan")

    overhead_us = (py_s - in_f - rust_s) / py_batches * 1e6
    fast = cosim.swarm.minimize(zdt1, [(0.0, 1.0)] * args.dim, objectives=2, algorithm="dp-dzia-pso",
                                seed=seed, evals=args.evals, population=args.population)
    rows.append((seed, rust_s, py_s, in_f, py_batches, overhead_us, pymoo_s, hv(rust_front), hv(fast.front_f),
                 pymoo_hv))

print(f"ZDT1, {args.dim} variables, {args.evals} evaluations, population {args.population}")
print("seed  rust_s  python_s  in_f_s  batches  overhead_us/batch  pymoo_nsga2_s  hv_rust  hv_numpy  hv_pymoo")
for row in rows:
    print("{:4d}  {:6.3f}  {:8.3f}  {:6.3f}  {:7d}  {:17.2f}  {:13.3f}  {:7.4f}  {:9.4f}  {:8.4f}".format(*row))
med = lambda i: float(np.median([row[i] for row in rows]))  # noqa: E731
print(f"the call alone: {micro_us:.2f} us per batch of {args.population} points beyond f's own {f_us:.2f} us "
      f"(target < 10; {reps} calls)")
print(f"median: end to end {med(5):.2f} us per batch of {args.population} points beyond f's own time "
      f"(target < 10); cosim.swarm.minimize {med(2):.3f} s against pymoo NSGA-II {med(6):.3f} s: "
      f"{med(6) / med(2):.1f}x; hypervolume {med(8):.4f} against {med(9):.4f}")
