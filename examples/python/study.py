"""A study from Python: tune the fuzzy PID of the paper's 6-DOF arm briefly, then plot
the Pareto front and point A's tracking with matplotlib.

    python examples/python/study.py [OUT]

Needs the cosim package (`pip install ./python`) and matplotlib. Writes the run into OUT
(default `out-python`), and beside it `front_matplotlib.png` and `tracking_A.png`.
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files, no window
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import cosim  # noqa: E402

out = Path(sys.argv[1] if len(sys.argv) > 1 else "out-python")

# The quick preset (the paper's arm, circle and constraints), a smaller swarm.
config = cosim.config(
    preset="quick",
    seed=1,
    swarm={"population": 40, "iterations": 12},
)
result = cosim.run(config, out=out, force=True)
print(result)

ev, front = result.evaluations, result.front
# Only controllers that track (they meet the study's constraints) belong on the plot: the
# others hold penalties or drift.
ok = (ev["violation"] <= 0) & (ev["status"] == "ok")
fig, ax = plt.subplots(figsize=(6.4, 4.4), layout="constrained")
ax.scatter(ev["itae"][ok], ev["effort"][ok], s=10, color="0.75", label=f"feasible evaluations ({ok.sum()})")
front = np.sort(front, order="itae")
ax.plot(front["itae"], front["effort"], "o-", color="tab:blue", label=f"front ({len(front)})")
# The front's neighbourhood: a few far-off evaluations would squash it into one line.
span = front["effort"].max() - front["effort"].min()
top = min(np.quantile(ev["effort"][ok], 0.9), front["effort"].max() + 4 * span)
ax.set_ylim(front["effort"].min() - span, max(top, front["effort"].max() + span))
for name, point in sorted(result.points.items()):
    ax.annotate(name, (point["itae"], point["effort"]), xytext=(6, 6), textcoords="offset points",
                fontweight="bold")
ax.set_xlabel("ITAE of the joint error (rad·s²)")
ax.set_ylabel("effort (N·m·s)")
ax.set_title(f"{config['study']['controller']} on {config['study']['arm']}: the Pareto front")
ax.legend()
fig.savefig(out / "front_matplotlib.png", dpi=120)

t = result.traces("A")
dof = sum(1 for n in t.dtype.names if n.startswith("q_ref_"))
fig, axes = plt.subplots(2, 1, figsize=(6.4, 5.6), sharex=True, layout="constrained")
for j in range(1, dof + 1):
    axes[0].plot(t["t"], np.rad2deg(t[f"e_{j}"]), label=f"joint {j}")
    axes[1].plot(t["t"], t[f"tau_{j}"])
axes[0].set_ylabel("tracking error (deg)")
axes[0].legend(ncol=3, fontsize="small")
axes[1].set_ylabel("torque (N·m)")
axes[1].set_xlabel("t (s)")
axes[0].set_title("point A: the best tracking on the front")
fig.savefig(out / "tracking_A.png", dpi=120)
print(f"wrote {out / 'front_matplotlib.png'} and {out / 'tracking_A.png'}")
