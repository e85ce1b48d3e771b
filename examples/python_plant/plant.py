"""A cosim plant in Python: the built-in single-joint arm, integrated with numpy and
served by the `cosim` package (`cosim.plant.serve`), which speaks the plant contract.

Started by `cosim run --plant-cmd "python plant.py"`. Physics: the single-joint arm (a
titanium rod, radius 20 mm, length 300 mm, 4500 kg/m^3, along x from a revolute joint
about the base's z axis), damping 0.05 N m s/rad, armature 0.01 kg m^2, torque clamp
20 N m, range +-pi as a hard stop, the episode's gravity; the semi-implicit Euler step
of the built-in rapier plant (damping implicit, gravity at the step's start), all lanes
at once.
"""

from math import pi

import numpy as np

import cosim.plant

M = 4500.0 * pi * 0.02**2 * 0.3  # the rod's mass, kg
I = M * (3 * 0.02**2 + 0.3**2) / 12 + M * 0.15**2 + 0.01  # about the joint, + armature
LEVER = M * 0.15  # m times the centre of mass's distance from the joint


def step(q, qd, tau, dt, g):
    t = np.clip(tau, -20.0, 20.0) + LEVER * (np.cos(q) * g[1] - np.sin(q) * g[0])
    qd[:] = (I * qd + dt * t) / (I + dt * 0.05)
    q += dt * qd
    stopped = ((q > pi) & (qd > 0)) | ((q < -pi) & (qd < 0))
    np.clip(q, -pi, pi, out=q)
    qd[stopped] = 0.0


if __name__ == "__main__":
    cosim.plant.serve(step, dof=1, gravity=True, name="python-single-joint")
