"""The effective config of a study: a preset, a config file and overrides, layered and
checked by the same code as ``cosim config``."""

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Optional, Union

from . import _native

# The name a Python config has in cosim's messages ("in config NAME (layered on ...)").
_NAME = "given from Python"


class Config(Mapping):
    """An effective, checked study config (read-only mapping of its sections: ``seed``,
    ``study``, ``swarm``, ``ensemble``), as ``cosim config`` prints it.

    ``toml`` is its TOML text: save it to a file and ``cosim run --config FILE`` runs the
    same study. ``replace(**overrides)`` gives a new config with overrides on top.
    """

    def __init__(self, preset: str, toml: str, data: dict, note: Optional[str] = None):
        self.preset = preset
        self.toml = toml
        self._data = data
        self.note = note

    def __getitem__(self, key: str) -> Any:
        return self._data[key]

    def __iter__(self):
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __repr__(self) -> str:
        s, w = self._data["study"], self._data["swarm"]
        return (
            f"cosim.Config(preset={self.preset!r}, controller={s.get('controller')!r}, "
            f"algorithm={w.get('algorithm')!r}, population={w.get('population')}, "
            f"iterations={w.get('iterations')}, seed={self._data.get('seed')})"
        )

    def to_dict(self) -> dict:
        """The config as plain nested dicts (a copy)."""
        return json.loads(json.dumps(self._data))

    def replace(self, **overrides: Any) -> "Config":
        """This config with ``overrides`` on top (the same keys as :func:`config`)."""
        return _layered(self.preset, None, self.toml, overrides)

    def save(self, path: Union[str, Path]) -> Path:
        """Writes the TOML text to ``path`` (for ``cosim run --config PATH``)."""
        path = Path(path)
        path.write_text(self.toml)
        return path


def config(
    preset: Optional[str] = None, file: Union[str, Path, None] = None, **overrides: Any
) -> Config:
    """The effective config: the ``preset`` (``quick`` by default, ``paper``,
    ``single-joint``), the TOML ``file`` layered on it, then ``overrides``.

    Overrides are the config's own keys, as ``cosim config`` prints them: a section as a
    dict (``swarm={"population": 20}``), or a dotted key
    (``**{"swarm.population": 20}``); ``seed=3`` sets the top-level seed. A key left out
    keeps the value below it. A bad key or value raises :class:`cosim.CosimError` with the
    command line's message, which names the key.
    """
    return _layered(preset, file, None, overrides)


def _layered(
    preset: Optional[str], file: Union[str, Path, None], base_toml: Optional[str], overrides: dict
) -> Config:
    argv = ["config"]
    if preset is not None:
        argv += ["--preset", str(preset)]
    text = None
    if base_toml is not None or (overrides and file is not None):
        text = _native.layer_overrides(
            json.dumps(overrides, default=_jsonable),
            str(file) if file is not None else None,
            base_toml,
        )
    elif overrides:
        text = _native.layer_overrides(json.dumps(overrides, default=_jsonable))
    elif file is not None:
        argv += ["--config", str(file)]
    out = json.loads(_native.command(argv, (_NAME, text) if text is not None else None))
    return Config(preset or "quick", out["toml"], out["config"], out["note"])


def _jsonable(value: Any) -> Any:
    """numpy scalars and arrays, paths and tuples as JSON values."""
    if hasattr(value, "tolist"):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"{value!r} ({type(value).__name__}) is not a config value")
