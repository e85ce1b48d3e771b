"""Studies from Python against the command line: the same config gives the same
result.json; results read back as arrays; bad input raises the CLI's message and leaves
nothing behind; Ctrl-C stops cleanly and the run resumes."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

import cosim
from conftest import REPO, SMALL, cli, leftovers, run_id

COMMITTED = REPO / "python" / "tests" / "data" / "quick-pid"


def deterministic_text(path: Path) -> str:
    """result.json's text up to its last member, `run` (wall-clock times, the version):
    every byte of the config, best, front, evaluations and mechanisms."""
    text = path.read_text()
    cut = text.rfind('"run":')
    assert cut > 0, f"{path}: no `run` member"
    return text[:cut]


def test_a_study_from_python_writes_the_clis_result_byte_for_byte(tmp_path):
    study = tmp_path / "study.toml"
    study.write_text(
        textwrap.dedent(
            """
            seed = 7
            [study]
            duration = 0.3
            [swarm]
            population = 6
            iterations = 2
            [swarm.dynamic]
            min_population = 3
            max_population = 12
            """
        )
    )
    # Python: two workers over shared memory (the ensemble); the CLI: one worker.
    config = cosim.config(preset="quick", file=study)
    result = cosim.run(config, out=tmp_path / "py", workers=2, progress=False)
    cli("run", "--preset", "quick", "--config", study, "--workers", "1", "--out", tmp_path / "cli", "--quiet")
    py_text = deterministic_text(tmp_path / "py" / "result.json")
    cli_text = deterministic_text(tmp_path / "cli" / "result.json")
    # The ensemble's workers differ, and the config records them: every other byte agrees.
    py_json, cli_json = json.loads(py_text + '"run": null}'), json.loads(cli_text + '"run": null}')
    assert py_json["config"]["ensemble"]["workers"] == 2
    py_json["config"]["ensemble"]["workers"] = cli_json["config"]["ensemble"]["workers"]
    assert py_json == cli_json
    # With the same ensemble, the bytes themselves.
    again = cosim.run(config, out=tmp_path / "py1", workers=1, progress=False)
    assert deterministic_text(tmp_path / "py1" / "result.json") == cli_text
    assert len(result.evaluations) == len(again.evaluations) > 6
    # The config Python ran is the one `cosim config` prints for the same layers.
    printed = cli("config", "--preset", "quick", "--config", study).stdout
    assert config.toml == printed


def test_overrides_are_the_configs_keys_and_layer_like_a_file(tmp_path):
    a = cosim.config(preset="quick", seed=7, swarm={"population": 30, "iterations": 2})
    b = cosim.config(preset="quick", **{"seed": 7, "swarm.population": 30, "swarm.iterations": 2})
    assert a.toml == b.toml
    assert a["swarm"]["population"] == 30 and a["seed"] == 7
    # A key left out keeps the preset's value.
    assert a["swarm"]["algorithm"] == cosim.config(preset="quick")["swarm"]["algorithm"]
    c = a.replace(swarm={"iterations": 3})
    assert c["swarm"]["iterations"] == 3 and c["swarm"]["population"] == 30
    path = a.save(tmp_path / "a.toml")
    assert cli("config", "--preset", "quick", "--config", path).stdout == a.toml


@pytest.mark.parametrize(
    "overrides, says",
    [
        ({"swarm": {"population": 0}}, "population"),
        ({"study": {"duration": -1.0}}, "duration"),
        ({"study": {"controler": "pid"}}, "controler"),
        ({"swarm": {"algorithm": "ga"}}, "ga"),
        ({"study": {"arm": None}}, "None"),
    ],
)
def test_bad_config_raises_the_command_lines_message(tmp_path, overrides, says):
    with pytest.raises(cosim.CosimError) as err:
        cosim.config(preset="quick", **overrides)
    message = str(err.value)
    assert says in message, message
    if "None" not in says:
        # The command line, given the same layer as a file, says the same after the name.
        toml = tmp_path / "bad.toml"
        section, values = next(iter(overrides.items()))
        key, value = next(iter(values.items()))
        toml.write_text(f"[{section}]\n{key} = {json.dumps(value)}\n")
        done = cli("config", "--preset", "quick", "--config", toml, check=False)
        assert done.returncode != 0
        cli_message = done.stderr.strip().removeprefix("error: ")
        assert cli_message.replace(str(toml), "given from Python") == message


def test_a_refused_run_raises_and_leaves_no_process_no_memory_no_files(tmp_path):
    rid = run_id("refused")
    out = tmp_path / "out"
    # An arm of six joints with a plant of one: every episode is refused by the plant.
    config = cosim.config(
        preset="quick",
        **SMALL,
        **{"ensemble.run_id": rid, "ensemble.plant_cmd": f"{sys.executable} {REPO}/examples/python_plant/plant.py"},
    )
    with pytest.raises(cosim.CosimError) as err:
        cosim.run(config, out=out, progress=False)
    assert "joint" in str(err.value), str(err.value)
    assert leftovers(rid) == ([], [])
    # Nothing written but the checkpoint that lets it resume once fixed, or nothing.
    assert not (out / "result.json").exists()
    # A run directory that holds another run is refused, before anything starts.
    done = tmp_path / "done"
    cosim.run(cosim.config(preset="quick", **SMALL), out=done, progress=False)
    before = sorted(p.name for p in done.iterdir())
    with pytest.raises(cosim.CosimError, match="force"):
        cosim.run(cosim.config(preset="quick", **SMALL), out=done, progress=False)
    assert sorted(p.name for p in done.iterdir()) == before


def test_load_reads_a_committed_run_as_arrays():
    r = cosim.load(COMMITTED)
    data = json.loads((COMMITTED / "result.json").read_text())
    assert len(r.evaluations) == len(data["evaluations"])
    assert r.evaluations.dtype.names[: len(r.measures)] == tuple(r.measures)
    np.testing.assert_array_equal(r.evaluations["params"], np.array([e["params"] for e in data["evaluations"]]))
    np.testing.assert_array_equal(r.evaluations["itae"], [e["objectives"]["itae"] for e in data["evaluations"]])
    assert list(r.evaluations["status"]) == [e["status"] for e in data["evaluations"]]
    assert r.front.shape == (len(data["front"]),)
    assert r.best["params"].tolist() == data["best"]["params"]
    assert r.param_names[:3] == ["kp[0]", "ki[0]", "kd[0]"] or len(r.param_names) == r.front["params"].shape[1]
    assert set(r.points) == {"A", "B", "C"}
    # A is the front's least in the first objective.
    first = r.objectives[0]
    assert r.points["A"][first] == r.front[first].min()
    t = r.traces("A")
    assert t.dtype.names[:6] == ("t", "q_ref_1", "q_1", "qd_1", "e_1", "tau_1")
    assert len(t) > 10 and np.all(np.diff(t["t"]) > 0)
    assert r._repr_png_()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ValueError):
        r.traces("D")
    with pytest.raises(FileNotFoundError, match="result.json"):
        cosim.load(COMMITTED / "nowhere")


def test_to_pandas_has_a_column_per_measure_and_parameter():
    pd = pytest.importorskip("pandas")
    r = cosim.load(COMMITTED)
    df = r.front.to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert list(df.columns) == r.measures + ["violation"] + r.param_names
    assert len(df) == len(r.front)


def test_eval_gives_the_runs_own_measures_of_its_best():
    r = cosim.load(COMMITTED)
    e = cosim.eval(r.best["params"], r)
    assert e["objectives"] == r.best["objectives"]
    assert e["feasible"] == (r.best["violation"] <= 0)
    with pytest.raises(cosim.CosimError, match="parameters"):
        cosim.eval([1.0, 2.0], r)


def test_eval_scores_a_controller_on_held_out_plant_variants():
    r = cosim.load(COMMITTED)
    perturbations = REPO / "docs" / "robust" / "robust.toml"
    assert r.variants == []  # a nominal study
    e = cosim.eval(r.best["params"], r, variants_seed=3, variants=4, variants_of=perturbations)
    assert len(e["per_variant"]) == 4
    assert e["variants"]["seed"] == 3 and e["variants"]["count"] == 4
    worst = max(v["objectives"]["itae"] for v in e["per_variant"])
    assert e["objectives"]["itae"] == worst  # the perturbations' aggregate is "worst"
    assert e["variants"]["measures"]["itae"]["max"] == worst
    # On the nominal plant: the run's own measures.
    assert cosim.eval(r.best["params"], r, nominal=True)["objectives"] == r.best["objectives"]


INTERRUPTED = """
import sys, cosim
config = cosim.config(preset="quick", seed=7, study={"duration": 1.5},
                      swarm={"population": 6, "iterations": 40,
                             "dynamic": {"min_population": 3, "max_population": 12}},
                      ensemble={"workers": 1, "lanes": 2, "run_id": sys.argv[2]})
try:
    cosim.run(config, out=sys.argv[1], progress=True)
except KeyboardInterrupt as e:
    print("KeyboardInterrupt:", e)
    sys.exit(3)
"""


def test_ctrl_c_stops_cleanly_keeps_the_checkpoint_and_the_run_resumes(tmp_path):
    rid = run_id("sigint")
    out = tmp_path / "out"
    script = tmp_path / "study.py"
    script.write_text(INTERRUPTED)
    p = subprocess.Popen(
        [sys.executable, script, out, rid],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=dict(os.environ, IOX2_LOG_LEVEL="Error"),
        # A test run in the background (`cmd &` in a script) inherits SIGINT ignored, and
        # Python then installs no handler for it: give the child the default back.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.time() + 120
    while not (out / "checkpoint.json").exists() and not list(out.glob("checkpoint*")):
        assert p.poll() is None, p.communicate()
        assert time.time() < deadline, "no checkpoint after 120 s"
        time.sleep(0.05)
    p.send_signal(signal.SIGINT)
    stdout, stderr = p.communicate(timeout=120)
    assert p.returncode == 3, (stdout, stderr)
    assert "resume" in stdout, stdout
    assert leftovers(rid) == ([], [])
    assert not (out / "result.json").exists()
    resumed = cosim.run(resume=out, progress=False)
    assert len(resumed.evaluations) > 6 * 20
    # The same as the run uninterrupted.
    whole = tmp_path / "whole"
    config = cosim.config(
        preset="quick", seed=7, study={"duration": 1.5},
        swarm={"population": 6, "iterations": 40, "dynamic": {"min_population": 3, "max_population": 12}},
        ensemble={"workers": 1, "lanes": 2},
    )
    cosim.run(config, out=whole, progress=False)
    a = json.loads((out / "result.json").read_text())
    b = json.loads((whole / "result.json").read_text())
    assert a["evaluations"] == b["evaluations"] and a["front"] == b["front"]


def test_compare_writes_the_command_lines_comparison(tmp_path):
    config = cosim.config(preset="quick", **SMALL)
    got = cosim.compare(config, seeds=[1, 2], evals=12, algorithms=["pso", "dp-dzia-pso"],
                        out=tmp_path / "py", progress=False)
    assert got["seeds"] == [1, 2] and got["evals"] == 12
    assert [a for a in got["algorithms"]] and "verdict" in got
    assert (tmp_path / "py" / "compare.md").is_file()
    config.save(tmp_path / "study.toml")
    cli("compare", "--preset", "quick", "--config", tmp_path / "study.toml", "--seeds", "1,2", "--evals", 12,
        "--algorithms", "pso,dp-dzia-pso", "--out", tmp_path / "cli", "--quiet")
    theirs = json.loads((tmp_path / "cli" / "compare.json").read_text())
    # Every run's figures but its wall-clock seconds.
    for run in got["runs"] + theirs["runs"]:
        run.pop("seconds")
    assert got["runs"] == theirs["runs"] and got["verdict"] == theirs["verdict"]
