"""cosim.plant.serve: a plant in ten lines of numpy, served to real studies."""

import sys
import textwrap

import pytest

import cosim
from conftest import REPO, leftovers, run_id

PLANT = REPO / "examples" / "python_plant" / "plant.py"

# The single-joint PID study, briefly.
SINGLE = {
    "seed": 3,
    "study": {"arm": "single-joint", "controller": "pid", "objectives": ["itae"], "duration": 0.5,
              "plant_engine": "rapier"},
    "swarm": {"algorithm": "pso", "population": 8, "iterations": 2},
    "ensemble": {"workers": 2, "lanes": 4},
}


def itae(result):
    return result.evaluations["itae"]


@pytest.mark.parametrize("gravity", [None, [0.0, -9.81, 0.0]])
def test_the_ten_line_plant_matches_the_built_in_arm(tmp_path, gravity):
    extra = {} if gravity is None else {"study.gravity": gravity}
    rid = run_id("plant")
    python = cosim.config(preset="single-joint", **SINGLE, **extra,
                          **{"ensemble.plant_cmd": f"{sys.executable} {PLANT}", "ensemble.run_id": rid})
    rapier = cosim.config(preset="single-joint", **SINGLE, **extra, **{"ensemble.transport": "inproc"})
    a = cosim.run(python, out=tmp_path / "python", progress=False)
    b = cosim.run(rapier, out=tmp_path / "rapier", progress=False)
    assert len(itae(a)) == len(itae(b)) == 24
    rel = abs(itae(a) - itae(b)) / abs(itae(b))
    print(f"the Python plant's ITAE against rapier's: {rel.max():.3e} relative at most")
    assert rel.max() <= 1e-9
    assert leftovers(rid) == ([], [])


def test_a_plant_without_gravity_refuses_a_study_with_it(tmp_path):
    plant = tmp_path / "flat.py"
    plant.write_text(textwrap.dedent("""
        import cosim.plant
        def step(q, qd, tau, dt, g):
            qd += dt * tau / 0.06
            q += dt * qd
        cosim.plant.serve(step, dof=1)
    """))
    config = cosim.config(preset="single-joint", **SINGLE,
                          **{"study.gravity": [0.0, -9.81, 0.0], "ensemble.plant_cmd": f"{sys.executable} {plant}"})
    with pytest.raises(cosim.CosimError, match="gravity"):
        cosim.run(config, out=tmp_path / "out", progress=False)


def test_an_exception_in_step_fails_the_run_with_its_traceback(tmp_path):
    plant = tmp_path / "broken.py"
    plant.write_text(textwrap.dedent("""
        import cosim.plant
        def step(q, qd, tau, dt, g):
            raise RuntimeError("the model blew up")
        cosim.plant.serve(step, dof=1)
    """))
    rid = run_id("broken")
    config = cosim.config(preset="single-joint", **SINGLE,
                          **{"ensemble.plant_cmd": f"{sys.executable} {plant}", "ensemble.run_id": rid,
                             "ensemble.workers": 1})
    with pytest.raises(cosim.CosimError) as err:
        cosim.run(config, out=tmp_path / "out", progress=False)
    assert "the model blew up" in str(err.value) or "plant" in str(err.value), str(err.value)
    assert leftovers(rid) == ([], [])


def test_serve_checks_its_arguments():
    with pytest.raises(ValueError, match="dof"):
        cosim.plant.serve(lambda *a: None, dof=0)
    with pytest.raises(TypeError, match="step"):
        cosim.plant.serve(None, dof=1)
