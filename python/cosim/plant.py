"""A cosim plant written in Python: ``serve(step, dof=...)`` and nothing else.

The package speaks the plant contract (docs/plant-contract.md in the repository): the
hello, each episode's lanes, initial state and gravity, the lock-step exchange with the
controller, refusals, timeouts, SIGTERM and SIGINT, and leaving when the coordinator goes
away. Your ``step`` only advances the physics::

    import numpy as np
    import cosim.plant

    def step(q, qd, tau, dt, gravity):
        qdd = tau / 0.06            # every lane at once: arrays of shape (lanes, dof)
        qd += dt * qdd              # write the next state into q and qd, in place
        q += dt * qd

    cosim.plant.serve(step, dof=1)

Run it as a study's plant with ``cosim run --plant-cmd "python my_plant.py" ...``: it
serves the worker named by ``COSIM_RUN`` and ``COSIM_WORKER``, which ``cosim run`` sets.
"""

import os
from typing import Callable, Optional

import numpy as np

from . import _native

__all__ = ["serve"]


def serve(
    step: Callable,
    dof: int,
    *,
    gravity: bool = False,
    name: str = "python-plant",
    reset: Optional[Callable] = None,
    substeps: Optional[int] = None,
    run: Optional[str] = None,
    worker: Optional[int] = None,
) -> None:
    """Serves this process as the plant of one worker until the coordinator shuts it
    down, SIGTERM or SIGINT arrives, or the coordinator goes away; then returns.

    ``step(q, qd, tau, dt, gravity)`` advances every lane by ``dt`` seconds under the
    torques ``tau``, writing the next joint positions and velocities into ``q`` and ``qd``
    in place (or returning them as a tuple ``(q, qd)``). ``q``, ``qd`` and ``tau`` are
    float64 arrays of shape ``(lanes, dof)``; ``gravity`` is the episode's gravity in the
    arm's base frame (three floats, m/s²).

    - ``gravity=False`` (the default) says the plant models no gravity: an episode with
      gravity is refused (status ``GravityUnsupported``) instead of simulated without.
    - A lane given a non-finite torque gets zero torque in ``step`` and reads NaN until
      its next episode, as in the built-in plants (the controller counts it diverged).
    - ``substeps`` (default ``$COSIM_SUBSTEPS``, which ``cosim run`` sets from
      ``study.substeps``, else 1) splits each control period into that many calls of
      ``step`` of ``dt / substeps`` each, the torques held.
    - ``reset(q, qd)``, if given, is called at the start of each episode after ``q`` and
      ``qd`` hold its initial state (for a plant with state beyond them).
    - An exception in ``step`` or ``reset`` is printed with its traceback and fails the
      episode; the coordinator reports it with this process's stderr.
    - ``run`` and ``worker`` default to ``$COSIM_RUN`` and ``$COSIM_WORKER``.
    """
    if not callable(step):
        raise TypeError("step must be a function step(q, qd, tau, dt, gravity)")
    if reset is not None and not callable(reset):
        raise TypeError("reset must be a function reset(q, qd)")
    if substeps is None:
        text = os.environ.get("COSIM_SUBSTEPS", "1")
        try:
            substeps = int(text)
        except ValueError:
            raise ValueError(f"COSIM_SUBSTEPS={text!r} is not a whole number") from None
    if not 1 <= int(substeps) <= 1000:
        raise ValueError(f"substeps={substeps}: give 1 to 1000 steps per control period")
    limits = _native.limits()
    if not 1 <= int(dof) <= limits["max_dof"]:
        raise ValueError(f"dof={dof}: a cosim plant has 1 to {limits['max_dof']} joints")
    driver = _Driver(step, int(dof), bool(gravity), reset, int(substeps))
    _native.serve_plant(driver, int(dof), str(name), run, worker)


class _Driver:
    """What the native server calls: ``_begin`` allocates the episode's arrays and gives
    their addresses, ``_reset`` and ``_step`` call the user's functions. The arrays stay
    alive (attributes) until the next ``_begin``."""

    def __init__(self, step, dof, gravity, reset, substeps):
        self.user_step, self.dof, self.models_gravity = step, dof, gravity
        self.user_reset, self.substeps = reset, substeps
        self.gravity = (0.0, 0.0, 0.0)

    def _begin(self, lanes, gravity):
        if not self.models_gravity and any(g != 0.0 for g in gravity):
            return None
        self.gravity = tuple(float(g) for g in gravity)
        shape = (lanes, self.dof)
        self.q, self.qd, self.tau = (np.zeros(shape) for _ in range(3))
        return tuple(a.__array_interface__["data"][0] for a in (self.q, self.qd, self.tau))

    def _reset(self):
        if self.user_reset is not None:
            self.user_reset(self.q, self.qd)

    def _step(self, dt):
        h = dt / self.substeps
        for _ in range(self.substeps):
            out = self.user_step(self.q, self.qd, self.tau, h, self.gravity)
            if out is not None:
                q, qd = out
                self.q[...] = q
                self.qd[...] = qd
