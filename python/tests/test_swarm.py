"""cosim.swarm.minimize: the Rust library's run, bit for bit, on a Python function."""

import json

import numpy as np
import pytest

import cosim.swarm
from conftest import cli


def zdt1(x):
    """ZDT1 with the Rust test problem's arithmetic, operation for operation (its sum runs
    left to right, which numpy's pairwise sum does not)."""
    n = x.shape[1]
    s = np.zeros(len(x))
    for j in range(1, n):
        s = s + x[:, j]
    g = 1.0 + 9.0 * s / (n - 1)
    f1 = x[:, 0]
    return np.column_stack([f1, g * (1.0 - np.sqrt(f1 / g))])


@pytest.mark.parametrize("algorithm", ["pso", "dp-dzia-pso"])
def test_zdt1_gives_the_rust_librarys_front_for_the_same_seed(tmp_path, algorithm):
    cli("optimize", "--problem", "zdt1", "--algorithm", algorithm, "--evals", 3000, "--population", 100,
        "--seed", 5, "--out", tmp_path)
    rust = json.loads((tmp_path / "front.json").read_text())
    r = cosim.swarm.minimize(zdt1, [(0.0, 1.0)] * 30, objectives=2, algorithm=algorithm, seed=5,
                             evals=3000, population=100)
    assert r.evaluations == 3000
    assert r.front_f.tolist() == rust["points"]
    assert r.front_x.tolist() == rust["params"]
    hv = r.hypervolume(reference=(1.1, 1.1), ideal=(0.0, 0.0), nadir=(1.0, 1.0))
    assert 0 < hv < 1.1 * 1.1
    again = cosim.swarm.minimize(zdt1, [(0.0, 1.0)] * 30, objectives=2, algorithm=algorithm, seed=5,
                                 evals=3000, population=100)
    assert again.front_f.tolist() == r.front_f.tolist()
    other = cosim.swarm.minimize(zdt1, [(0.0, 1.0)] * 30, objectives=2, algorithm=algorithm, seed=6,
                                 evals=3000, population=100)
    assert other.front_f.tolist() != r.front_f.tolist()


def test_one_objective_finds_a_shifted_quadratics_minimum():
    centre = np.array([1.5, -2.0, 0.25])
    batches = []

    def f(x):
        batches.append(len(x))
        return ((x - centre) ** 2).sum(axis=1)

    r = cosim.swarm.minimize(f, [(-5, 5)] * 3, seed=7, evals=5000, population=50)
    assert r.evaluations == 5000 == sum(batches)
    assert np.abs(r.best_x - centre).max() < 1e-3
    assert r.best_f.shape == (1,)
    assert len(r.history) == r.iterations + 1
    assert r.history_array("evaluations")[-1] == 5000


def test_bad_problems_raise_in_words():
    with pytest.raises(ValueError, match="shape"):
        cosim.swarm.minimize(lambda x: np.zeros((len(x), 3)), [(0, 1)] * 2, objectives=2, evals=100)
    with pytest.raises(ValueError, match="finite"):
        cosim.swarm.minimize(lambda x: np.full(len(x), np.nan), [(0, 1)] * 2, evals=100)
    with pytest.raises(ZeroDivisionError):
        cosim.swarm.minimize(lambda x: 1 / 0, [(0, 1)] * 2, evals=100)
    with pytest.raises(ValueError, match="lo < hi"):
        cosim.swarm.minimize(lambda x: x[:, 0], [(1, 0)], evals=100)
    with pytest.raises(ValueError, match="budget"):
        cosim.swarm.minimize(lambda x: x[:, 0], [(0, 1)])
    with pytest.raises(ValueError, match="algorithm"):
        cosim.swarm.minimize(lambda x: x[:, 0], [(0, 1)], algorithm="ga", evals=10)
    with pytest.raises(ValueError, match="objectives"):
        cosim.swarm.minimize(lambda x: x, [(0, 1)], objectives=3, evals=10)
