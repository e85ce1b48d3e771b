"""A finished run's directory as arrays: ``result.json`` (config, best, front, every
evaluation) and the report's files beside it (points A, B and C, their traces, the
figures)."""

import csv
import json
from pathlib import Path
from typing import Dict, List, Optional, Union

import numpy as np

__all__ = ["Result", "Table", "load"]

# The report's front figure, shown by a notebook.
_FRONT_PNG = "fig09_front.png"


class Table(np.ndarray):
    """A numpy structured array with named columns (one row per point): the measures of
    each episode (``itae``, ``effort``, ``max_tool_deviation_mm``, ...), ``violation``,
    and ``params`` (every parameter, an ``(n, P)`` block; their names are
    ``param_names``)."""

    param_names: List[str]

    def __array_finalize__(self, obj):
        self.param_names = getattr(obj, "param_names", [])

    def to_pandas(self):
        """The table as a pandas DataFrame, one column per measure and per parameter
        (needs pandas)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("to_pandas needs pandas: pip install pandas") from None
        arr = np.asarray(self).view(np.ndarray)
        columns = {}
        for name in arr.dtype.names:
            if name == "params":
                block = arr["params"].reshape(len(arr), -1)
                names = self.param_names or [f"p{i}" for i in range(block.shape[1])]
                for i, n in enumerate(names):
                    columns[n] = block[:, i]
            else:
                columns[name] = arr[name]
        return pd.DataFrame(columns)


def _table(records: List[dict], measures: List[str], n_params: int, extra, names) -> Table:
    dtype = [(m, "f8") for m in measures] + [("violation", "f8")]
    dtype += [(name, kind) for name, kind, _ in extra]
    dtype.append(("params", "f8", (n_params,)))
    out = np.zeros(len(records), dtype=dtype)
    for i, r in enumerate(records):
        obj = r["objectives"]
        for m in measures:
            v = obj.get(m)
            out[m][i] = np.nan if v is None else v
        out["violation"][i] = r.get("violation", 0.0)
        for name, _, get in extra:
            out[name][i] = get(r)
        out["params"][i] = r["params"]
    t = out.view(Table)
    t.param_names = list(names)
    return t


class Result:
    """A run's result (what ``cosim.run`` returns and ``cosim.load`` reads).

    - ``config``: the effective config the run ran (a dict, as in ``result.json``);
    - ``best``: the best controller (one objective) or the front's knee (two), as a dict
      with ``params`` (an array), ``objectives`` (every measure) and ``violation``;
    - ``front``, ``evaluations``: :class:`Table` s (``evaluations`` also has
      ``iteration``, ``particle`` and ``status``);
    - ``points``: the report's points ``A``, ``B`` and ``C`` (rows of ``front``), and
      ``traces(point)`` point A, B or C replayed step by step;
    - ``feasible``, ``mechanisms``, ``run`` (seconds, evaluations per second, termination,
      version, hosts), ``dir``;
    - ``variants``: a robust study's plant variants (dicts: payload, scales, noise, delay),
      on which every evaluation was scored; empty for a nominal study.
    """

    def __init__(self, directory: Union[str, Path]):
        self.dir = Path(directory)
        path = self.dir / "result.json" if self.dir.is_dir() else self.dir
        if path.name == "result.json" and not self.dir.is_dir():
            self.dir = path.parent
        if not path.is_file():
            raise FileNotFoundError(
                f"{path}: no result.json here; give the --out directory of a finished cosim run"
            )
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
        for key in ("config", "best", "front", "evaluations"):
            if key not in data:
                raise ValueError(f"{path} is not a cosim result: it has no `{key}`")
        self.data = data
        self.config: dict = data["config"]
        self.feasible: bool = data.get("feasible", True)
        self.mechanisms: dict = data.get("mechanisms", {})
        self.variants: List[dict] = data.get("variants", [])
        self.run: dict = data.get("run", {})
        measures = list(data["best"]["objectives"].keys())
        self.measures: List[str] = measures
        self.objectives: List[str] = list(self.config["study"].get("objectives", []))
        n = len(data["best"]["params"])
        names = self._param_names(n)
        self.param_names = names
        self.best: dict = {
            "params": np.array(data["best"]["params"], dtype=np.float64),
            "objectives": dict(data["best"]["objectives"]),
            "violation": data["best"].get("violation", 0.0),
        }
        self.front: Table = _table(data["front"], measures, n, [], names)
        self.evaluations: Table = _table(
            data["evaluations"],
            measures,
            n,
            [
                ("iteration", "i8", lambda r: r["iteration"]),
                ("particle", "i8", lambda r: r["particle"]),
                ("status", "U8", lambda r: r["status"]),
            ],
            names,
        )
        self.points: Dict[str, np.void] = self._points()

    def _param_names(self, n: int) -> List[str]:
        """The parameters' names, from the report's front.csv (after ``violation``)."""
        path = self.dir / "front.csv"
        if path.is_file():
            with open(path, newline="", encoding="utf-8") as f:
                header = next(csv.reader(f), [])
            if "violation" in header:
                names = header[header.index("violation") + 1 :]
                if len(names) == n:
                    return names
        return [f"p{i}" for i in range(n)]

    def _points(self) -> Dict[str, np.void]:
        """Points A, B and C as the report chose them (front.csv's ``role``)."""
        path = self.dir / "front.csv"
        out: Dict[str, np.void] = {}
        if not path.is_file():
            return out
        with open(path, newline="", encoding="utf-8") as f:
            rows = list(csv.DictReader(f))
        for row in rows:
            for role in (row.get("role") or "").replace("+", " ").replace("/", " ").split():
                i = int(row["index"])
                if 0 <= i < len(self.front):
                    out[role] = self.front[i]
        return out

    def traces(self, point: str = "A") -> np.ndarray:
        """Point ``A``, ``B`` or ``C`` replayed step by step (the report's
        ``traces_P.csv``): a structured array with ``t``, then per joint ``q_ref_J``,
        ``q_J``, ``qd_J``, ``e_J``, ``tau_J``, then the tool's reference and actual
        position and its deviation."""
        point = str(point).upper()
        if point not in ("A", "B", "C"):
            raise ValueError(f"point={point!r}: give 'A', 'B' or 'C'")
        path = self.dir / f"traces_{point}.csv"
        if not path.is_file():
            raise FileNotFoundError(
                f"{path}: no trace of point {point}; `cosim report {self.dir}` writes the traces "
                "(a run whose plant was a --plant-cmd process, or whose point diverged, has none)"
            )
        return np.genfromtxt(path, delimiter=",", names=True, dtype=np.float64, deletechars="")

    def figure(self, name: str = _FRONT_PNG) -> Path:
        """The path of one of the report's figures (default: the front)."""
        path = self.dir / name
        if not path.is_file():
            raise FileNotFoundError(f"{path}: no such figure; `cosim report {self.dir}` draws them")
        return path

    def _repr_png_(self) -> Optional[bytes]:
        path = self.dir / _FRONT_PNG
        return path.read_bytes() if path.is_file() else None

    def __repr__(self) -> str:
        s = self.config["study"]
        best = ", ".join(
            f"{k} {self.best['objectives'][k]:.6g}" for k in self.objectives if k in self.best["objectives"]
        )
        return (
            f"cosim.Result({str(self.dir)!r}: {s.get('controller')} on {s.get('arm')}, "
            f"{len(self.evaluations)} evaluations, front of {len(self.front)}, best {best}"
            f"{'' if self.feasible else ', NOT feasible'})"
        )


def load(directory: Union[str, Path]) -> Result:
    """Reads the run in ``directory`` (the ``--out`` of ``cosim run``, or its
    ``result.json``)."""
    return Result(directory)
