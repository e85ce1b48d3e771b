"""cosim from Python: run studies, read their results as numpy arrays, serve a plant
written in Python, and use cosim's particle swarms on any problem.

A study runs on the same plant and controller processes as the ``cosim`` command line
(started as ``python -m cosim._worker``), with the same config layering, checks and
messages, and writes the same ``result.json``::

    import cosim
    config = cosim.config(preset="quick", swarm={"population": 20, "iterations": 5})
    result = cosim.run(config, out="out", workers=2)
    result.front            # numpy structured array, one row per front point
    result.traces("A")      # point A replayed step by step
    cosim.load("out")       # any run directory

See ``docs/python.md`` in the repository for the manual.
"""

import sys as _sys

from . import _native
from ._native import CosimError
from ._config import Config, config
from ._result import Result, load
from ._study import compare, eval, run  # noqa: A004 (eval: the CLI's name)
from . import plant, swarm

__version__ = _native.__version__
__all__ = [
    "CosimError",
    "Config",
    "Result",
    "compare",
    "config",
    "eval",
    "load",
    "plant",
    "run",
    "swarm",
]

# The worker processes of a study are this interpreter running cosim._worker, not the
# cosim executable.
_native.set_worker_program([_sys.executable, "-m", "cosim._worker"])
