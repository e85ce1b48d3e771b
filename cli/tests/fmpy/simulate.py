"""Validates an FMU with FMPy and simulates it under constant joint torques.

Usage: python simulate.py FMU STOP_TIME STEP_SIZE TAU_JSON Q0_JSON

Prints FMPy's validation problems and exits 1 if there are any; otherwise simulates the
co-simulation FMU from 0 to STOP_TIME with communication step STEP_SIZE, the inputs
tau[1..n] held at TAU_JSON (a JSON list) and the parameters q0[1..n] at Q0_JSON, and
prints one JSON line per output point: {"time": t, "q": [...], "qd": [...]}, each number
as Python's repr (which reads back to the same bits).
"""

import json
import sys

import numpy as np
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu


def main():
    fmu, stop, step, tau, q0 = sys.argv[1:6]
    stop, step, tau, q0 = float(stop), float(step), json.loads(tau), json.loads(q0)
    problems = validate_fmu(fmu)
    if problems:
        for p in problems:
            print(f"FMPy validation: {p}", file=sys.stderr)
        sys.exit(1)
    md = read_model_description(fmu)
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    if len(inputs) != len(tau):
        print(f"the FMU has {len(inputs)} inputs, {len(tau)} torques given", file=sys.stderr)
        sys.exit(1)
    dof = len(tau)
    # Two rows of the same torques: FMPy's interpolation between them is exactly them.
    dtype = [("time", np.float64)] + [(f"tau[{i + 1}]", np.float64) for i in range(dof)]
    signals = np.array([(0.0, *tau), (stop, *tau)], dtype=dtype)
    outputs = [f"q[{i + 1}]" for i in range(dof)] + [f"qd[{i + 1}]" for i in range(dof)]
    result = simulate_fmu(
        fmu,
        fmi_type="CoSimulation",
        start_time=0.0,
        stop_time=stop,
        step_size=step,
        output_interval=step,
        input=signals,
        output=outputs,
        start_values={f"q0[{i + 1}]": q0[i] for i in range(dof)},
    )
    for row in result:
        q = [float(row[f"q[{i + 1}]"]) for i in range(dof)]
        qd = [float(row[f"qd[{i + 1}]"]) for i in range(dof)]
        print(json.dumps({"time": float(row["time"]), "q": q, "qd": qd}))


if __name__ == "__main__":
    main()
