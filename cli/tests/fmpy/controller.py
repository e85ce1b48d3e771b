"""Validates a controller FMU (`cosim export fmu --controller`) with FMPy and simulates it
under constant inputs.

Usage: python controller.py FMU STOP_TIME Q_REF_JSON

Prints FMPy's validation problems and exits 1 if there are any; otherwise simulates the
FMU from 0 to STOP_TIME at its own step size (the tuned period), the inputs q_ref[1..n]
set to Q_REF_JSON (a JSON list) and q, qd_ref, qd left at 0, and prints one JSON line per
output point: {"time": t, "tau": [...]}, each number as Python's repr (which reads back
to the same bits).
"""

import json
import sys

from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu


def main():
    fmu, stop, q_ref = sys.argv[1:4]
    stop, q_ref = float(stop), json.loads(q_ref)
    problems = validate_fmu(fmu)
    if problems:
        for p in problems:
            print(f"FMPy validation: {p}", file=sys.stderr)
        sys.exit(1)
    md = read_model_description(fmu)
    step = float(md.defaultExperiment.stepSize)
    dof = len(q_ref)
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    if len(inputs) != 4 * dof:
        print(f"the FMU has {len(inputs)} inputs, expected {4 * dof}", file=sys.stderr)
        sys.exit(1)
    outputs = [f"tau[{i + 1}]" for i in range(dof)]
    result = simulate_fmu(
        fmu,
        fmi_type="CoSimulation",
        start_time=0.0,
        stop_time=stop,
        step_size=step,
        output_interval=step,
        output=outputs,
        # Start values, not an input table: FMPy interpolates a table's rows, an ulp off
        # the value now and then.
        start_values={f"q_ref[{i + 1}]": q_ref[i] for i in range(dof)},
    )
    for row in result:
        tau = [float(row[n]) for n in outputs]
        print(json.dumps({"time": float(row["time"]), "tau": tau}))


if __name__ == "__main__":
    main()
