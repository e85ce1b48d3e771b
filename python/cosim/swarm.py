"""cosim's particle swarms (PSO, DZIA-PSO, DP-DZIA-PSO) on any problem of one or two
objectives, scored a batch at a time::

    import numpy as np
    import cosim.swarm

    def zdt1(x):                      # x: (n, d); returns (n, 2)
        g = 1 + 9 * x[:, 1:].sum(axis=1) / (x.shape[1] - 1)
        return np.column_stack([x[:, 0], g * (1 - np.sqrt(x[:, 0] / g))])

    r = cosim.swarm.minimize(zdt1, [(0, 1)] * 30, objectives=2, seed=1, evals=25_000)
    r.front_f, r.hypervolume(reference=(1.1, 1.1))

The run is the Rust library's (``cosim_swarm``): the same seed, bounds, settings and
function give the same front, evaluation for evaluation.
"""

import json
from dataclasses import dataclass, field
from typing import Callable, List, Optional, Sequence, Tuple

import numpy as np

from . import _native

__all__ = ["minimize", "MinimizeResult", "ALGORITHMS"]

ALGORITHMS = ("pso", "dzia-pso", "dp-dzia-pso")


@dataclass
class MinimizeResult:
    """What :func:`minimize` found.

    - ``front_x`` ``(k, d)`` and ``front_f`` ``(k, m)``: the final archive (two
      objectives: the non-dominated front, sorted by the first objective; one: the best).
    - ``best_x``, ``best_f``: the best point (two objectives: the archive's knee).
    - ``history``: one dict per iteration (evaluations, population, best, archive size,
      and what each mechanism of the swarm did).
    - ``evaluations`` (exact), ``iterations``, ``termination``, ``algorithm``.
    """

    front_x: np.ndarray
    front_f: np.ndarray
    best_x: np.ndarray
    best_f: np.ndarray
    history: List[dict] = field(repr=False)
    evaluations: int
    iterations: int
    termination: str
    algorithm: str

    def hypervolume(
        self,
        reference: Tuple[float, float] = (1.1, 1.1),
        ideal: Optional[Tuple[float, float]] = None,
        nadir: Optional[Tuple[float, float]] = None,
    ) -> float:
        """The exact hypervolume of the two-objective front against ``reference``; with
        ``ideal`` and ``nadir`` (say the true front's), of the front normalised by them
        first, as ``cosim optimize`` reports it (reference (1.1, 1.1), ideal (0, 0) and
        nadir (1, 1) for ZDT1)."""
        if self.front_f.shape[1] != 2:
            raise ValueError("the hypervolume is that of a two-objective front")
        pts = [tuple(map(float, p)) for p in self.front_f]
        return _native.hypervolume(pts, tuple(reference), ideal, nadir)

    def history_array(self, key: str) -> np.ndarray:
        """One field of every iteration's record as an array (``"evaluations"``,
        ``"population"``, ``"archive_size"``, ``"dead_zone_resets"``, ...)."""
        return np.array([h[key] for h in self.history])


def _adapter(f: Callable, m: int) -> Callable[[bytes, int, int], bytes]:
    """What the native swarm calls per batch: the points' bytes as an ``(n, d)`` array for
    ``f``, and ``f``'s ``(n, m)`` answer as bytes."""

    def call(points: bytes, n: int, d: int) -> bytes:
        y = np.asarray(f(np.frombuffer(points, dtype=np.float64).reshape(n, d)), dtype=np.float64)
        if y.shape != (n, m):
            if m == 1 and y.shape == (n,):
                return y.tobytes()
            raise ValueError(
                f"f returned an array of shape {y.shape} for a batch of {n} points; "
                f"it must return shape ({n}, {m})"
            )
        return y.tobytes()

    return call


def minimize(
    f: Callable[[np.ndarray], np.ndarray],
    bounds: Sequence[Tuple[float, float]],
    objectives: int = 1,
    algorithm: str = "dp-dzia-pso",
    seed: int = 0,
    evals: Optional[int] = None,
    iterations: Optional[int] = None,
    population: Optional[int] = None,
    options: Optional[dict] = None,
) -> MinimizeResult:
    """Minimises ``f`` within ``bounds`` with one of cosim's swarms.

    ``f(x)`` gets a batch (an iteration's population) as an ``(n, d)`` float64 array and
    returns an ``(n, objectives)`` array of finite values (a 1-D array of ``n`` values
    for one objective). ``bounds`` is one ``(lo, hi)`` per variable. The budget is
    ``evals`` evaluations (counted exactly) or ``iterations``. ``algorithm`` is one of
    ``pso``, ``dzia-pso``, ``dp-dzia-pso``; ``population`` the initial population
    (default 200; a dynamic population's range follows it); ``options`` further swarm
    settings (the ``[swarm]`` keys of a cosim config, such as ``{"inertia": 0.6}``).

    Deterministic: the same arguments give the same result. An exception in ``f`` stops
    the run and is raised again here.
    """
    if algorithm not in ALGORITHMS:
        raise ValueError(f"algorithm={algorithm!r}: give one of {', '.join(ALGORITHMS)}")
    try:
        bounds = [(float(lo), float(hi)) for lo, hi in bounds]
    except (TypeError, ValueError):
        raise ValueError("bounds must be a sequence of (lo, hi) pairs of numbers") from None
    m = int(objectives)
    call = _adapter(f, m)
    out = _native.minimize(
        call,
        bounds,
        m,
        algorithm,
        int(seed),
        None if evals is None else int(evals),
        None if iterations is None else int(iterations),
        None if population is None else int(population),
        None if options is None else json.dumps(options),
    )
    k, d = out["front_len"], len(bounds)
    return MinimizeResult(
        front_x=np.frombuffer(out["front_x"], dtype=np.float64).reshape(k, d),
        front_f=np.frombuffer(out["front_f"], dtype=np.float64).reshape(k, m),
        best_x=np.array(out.get("best_x", []), dtype=np.float64),
        best_f=np.array(out.get("best_f", []), dtype=np.float64),
        history=json.loads(out["history"]),
        evaluations=out["evaluations"],
        iterations=out["iterations"],
        termination=out["termination"],
        algorithm=out["algorithm"],
    )
