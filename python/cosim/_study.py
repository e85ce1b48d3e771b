"""Studies from Python: ``run``, ``eval`` and ``compare``, each the command line's own
code run in this process (the same checks, messages, processes and files)."""

import json
from pathlib import Path
from typing import Any, Iterable, Optional, Sequence, Union

from . import _native
from ._config import _NAME, Config, config as _config
from ._result import Result, load

__all__ = ["run", "eval", "compare"]


def _without_none(d: Any) -> Any:
    if isinstance(d, dict):
        return {k: _without_none(v) for k, v in d.items() if v is not None}
    return d


def _as_config(c: Union[Config, dict, None]) -> Config:
    if c is None:
        return _config()
    if isinstance(c, Config):
        return c
    if isinstance(c, dict):
        # A None is a key left out: the preset's value stays.
        return _config(**_without_none(c))
    raise TypeError(f"config must be a cosim.Config (cosim.config(...)) or a dict, not {type(c).__name__}")


def _study_argv(c: Config) -> list:
    return ["--preset", c.preset]


def run(
    config: Union[Config, dict, None] = None,
    out: Union[str, Path] = "out",
    workers: Optional[int] = None,
    lanes: Optional[int] = None,
    progress: bool = True,
    force: bool = False,
    resume: Union[str, Path, None] = None,
) -> Result:
    """Runs a study (``cosim run``) and returns its :class:`Result`.

    ``config`` is a :func:`cosim.config` (default: the quick preset); ``out`` the run
    directory (a directory holding another run is refused unless ``force``). ``workers``
    and ``lanes`` override the ensemble's. ``progress`` prints cosim's progress lines on
    stderr. ``resume=DIR`` continues an interrupted run from its checkpoint instead
    (with no ``config``).

    The study runs on the ensemble (plant and controller processes over shared memory)
    with the GIL released. Ctrl-C stops it cleanly, keeps its checkpoint, and raises
    ``KeyboardInterrupt`` whose message says how to resume.
    """
    argv = ["run"]
    text = None
    if resume is not None:
        if config is not None:
            raise ValueError("resume continues a run with the study it started with: leave out config")
        argv += ["--resume", str(resume)]
        out = resume
    else:
        c = _as_config(config)
        argv += _study_argv(c) + ["--out", str(out)]
        text = (_NAME, c.toml)
        if force:
            argv.append("--force")
    if workers is not None:
        argv += ["--workers", str(int(workers))]
    if lanes is not None:
        argv += ["--lanes", str(int(lanes))]
    if not progress:
        argv.append("--quiet")
    _native.command(argv, text)
    return load(out)


def eval(  # noqa: A001 (the command line's name)
    params: Union[Sequence[float], Any],
    config: Union[Config, dict, Result, None] = None,
    variants_seed: Optional[int] = None,
    variants: Optional[int] = None,
    variants_of: Union[str, Path, None] = None,
    nominal: bool = False,
) -> dict:
    """Evaluates one controller once (``cosim eval``): ``params`` under ``config`` (a
    :func:`cosim.config`, a dict or a :class:`Result`, whose study is used). Returns every
    measure of the episode (``objectives``), the ``minimised`` ones, ``violation``,
    ``feasible`` and ``status``.

    On plant variants (a robust study's, or a held-out set: ``variants_seed``,
    ``variants``, ``variants_of`` a config file or result.json whose ``[study.robust]``
    perturbations to draw from) it adds ``variants`` (each measure's min, median and max,
    ``feasible_share``) and ``per_variant``; ``nominal=True`` scores on the nominal plant
    alone."""
    values = [float(p) for p in getattr(params, "tolist", lambda: params)()]
    if not values:
        raise ValueError("params is empty: give the controller's parameters")
    extra = []
    if variants_seed is not None:
        extra += ["--variants-seed", str(int(variants_seed))]
    if variants is not None:
        extra += ["--variants", str(int(variants))]
    if variants_of is not None:
        extra += ["--variants-of", str(variants_of)]
    if nominal:
        extra += ["--nominal"]
    if isinstance(config, Result):
        # Under the run's own study, exactly: its result.json with these parameters as
        # its best, as `cosim eval --params-file` reads a result.
        import tempfile

        data = dict(config.data, best=dict(config.data["best"], params=values))
        with tempfile.TemporaryDirectory(prefix="cosim-eval-") as tmp:
            path = Path(tmp) / "result.json"
            path.write_text(json.dumps(data))
            return json.loads(_native.command(["eval", "--params-file", str(path)] + extra))
    c = _as_config(config)
    argv = ["eval"] + _study_argv(c) + ["--params", ",".join(repr(v) for v in values)] + extra
    return json.loads(_native.command(argv, (_NAME, c.toml)))


def compare(
    config: Union[Config, dict, None] = None,
    seeds: Union[str, Iterable[int]] = "1..5",
    evals: Optional[int] = None,
    algorithms: Optional[Iterable[str]] = None,
    out: Union[str, Path] = "compare",
    progress: bool = True,
) -> dict:
    """Compares the swarms on one study (``cosim compare``): the same seeds and budget
    for each algorithm, hypervolume, rank tests and a verdict. Writes ``out/compare.md``,
    ``compare.json`` and the figures, and returns ``compare.json`` as a dict."""
    c = _as_config(config)
    if not isinstance(seeds, str):
        seeds = ",".join(str(int(s)) for s in seeds)
    argv = ["compare"] + _study_argv(c) + ["--seeds", seeds, "--out", str(out)]
    if evals is not None:
        argv += ["--evals", str(int(evals))]
    if algorithms is not None:
        argv += ["--algorithms", ",".join(algorithms)]
    if not progress:
        argv.append("--quiet")
    _native.command(argv, (_NAME, c.toml))
    with open(Path(out) / "compare.json", encoding="utf-8") as f:
        return json.load(f)
