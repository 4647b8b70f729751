"""Extreme inputs through the built FMU (fmpy host): each one refused, with the
FMU's message, or answered, with its energy-balance residual; and the worst
wall time of one fmi2DoStep.

The residual is max |E_input - (E_kinetic + E_spring - their start) -
E_viscous - E_friction| over the communication points, divided by the
largest energy magnitude of the run (the 1e-9 of tests/fmi/test_properties.py).

    python benchmarks/extreme_inputs.py [--fmu FILE.fmu]
"""

import argparse
import tempfile
import time

import numpy as np
from fmpy.fmi1 import FMICallException

from phaseplane.fmi import build as build_fmu
from phaseplane.fmi.driver import FmuError, FmuRunner

FREE_MASS = {"mu": 0.0, "k": 0.0, "M_TK0": 0.0, "M_TS0": 0.0}
ENERGIES = ("E_input", "E_kinetic", "E_spring", "E_viscous", "E_friction")

# label, start values, step (s), steps, M_ext (constant or None), start time (s)
CASES = [
    ("phi = 1e300", {"phi": 1e300}, 1e-3, 10, None, 0.0),
    ("phi = 1e16", {"phi": 1e16}, 1e-3, 100, None, 0.0),
    ("phi = 1e6 (below 2**20)", {"phi": 1e6}, 1e-3, 1000, None, 0.0),
    ("omega = 1e9", {"omega": 1e9}, 1e-3, 10, None, 0.0),
    ("omega = 1e300", {"omega": 1e300}, 1e-3, 10, None, 0.0),
    ("omega = 1e6, 1 ms steps to 10 s", {"omega": 1e6}, 1e-3, 10_000, None, 0.0),
    ("omega = 1e6, 10 ms steps", {"omega": 1e6}, 1e-2, 10, None, 0.0),
    ("omega = 1e4, luz_gen = 0.5, 0.1 s steps", {"omega": 1e4, "luz_gen": 0.5}, 0.1, 10, None, 0.0),
    ("karnopp, one 1000 s step", {"solver": 1}, 1000.0, 1, None, 0.0),
    ("karnopp, 4 s steps", {"solver": 1}, 4.0, 2, None, 0.0),
    ("exact, one 1000 s step", {}, 1000.0, 1, None, 0.0),
    ("exact, one 140 s step", {}, 140.0, 1, None, 0.0),
    ("omega = 100, M_w0 = 100, 20 s steps", {"omega": 100.0, "M_w0": 100.0}, 20.0, 1, None, 0.0),
    ("omega = 100, M_w0 = 100, 1 s steps", {"omega": 100.0, "M_w0": 100.0}, 1.0, 20, None, 0.0),
    ("free mass, forced, 10^4 steps of 1 ms", FREE_MASS, 1e-3, 10_000, None, 0.0),
    ("free mass, free (M_w0 = 0), 1 ms", {**FREE_MASS, "M_w0": 0.0, "alpha_dot_start": 1.0}, 1e-3, 2000, None, 0.0),
    ("M_ext = -1e308", {}, 1e-3, 10, -1e308, 0.0),
    ("M_ext = 1e15", {}, 1e-3, 1000, 1e15, 0.0),
    ("M_w0 = 1e200", {"M_w0": 1e200}, 1e-3, 1000, None, 0.0),
    ("J = 1e-300", {"J": 1e-300}, 1e-3, 10, None, 0.0),
    ("J = 1e300", {"J": 1e300}, 1e-3, 1000, None, 0.0),
    ("k = 1e300", {"k": 1e300}, 1e-3, 10, None, 0.0),
    ("mu = 1e6 (mu/J = 2e6 1/s)", {"mu": 1e6}, 1e-3, 1000, None, 0.0),
    ("alpha_start = 1e300", {"alpha_start": 1e300}, 1e-3, 10, None, 0.0),
    ("alpha_start = 1e150", {"alpha_start": 1e150}, 1e-3, 10, None, 0.0),
    ("alpha_dot_start = 1e160", {"alpha_dot_start": 1e160}, 1e-3, 10, None, 0.0),
    ("start time 1e9 s", {}, 1e-3, 10, None, 1e9),
    ("start time 1e5 s", {}, 1e-3, 1000, None, 1e5),
    ("start time 5e4 s", {}, 1e-3, 1000, None, 5e4),
    ("doStep after fmi2Terminate", {}, 1e-3, 1, None, 0.0),
]


def run_case(runner, parameters, step, n, M_ext, t0, terminated=False):
    """(outcome, message, residual, worst step s) of one case."""
    try:
        runner.start({**parameters, **({} if M_ext is None else {"M_ext": M_ext})}, start_time=t0)
    except FmuError as e:
        where = "setting" if e.function.startswith("fmi2Set") else "initialization"
        return f"refused at {where} ({e.function}, status {e.status})", _message(runner), None, 0.0
    fmu, variables = runner.fmu, runner.variables
    if terminated:
        fmu.terminate()
    vrs = [variables[name].valueReference for name in ENERGIES]
    rows, worst, t = [fmu.getReal(vrs)], 0.0, t0
    for _ in range(n):
        start = time.perf_counter()
        try:
            fmu.doStep(t, step)
        except FMICallException as e:
            worst = max(worst, time.perf_counter() - start)
            return f"refused at t = {t:.6g} s (fmi2DoStep, status {e.status})", _message(runner), \
                _residual(rows), worst
        worst = max(worst, time.perf_counter() - start)
        t += step
        rows.append(fmu.getReal(vrs))
    return f"answered to t = {t:.6g} s", "", _residual(rows), worst


def _message(runner):
    return runner.log[-1][1] if runner.log else "(no message)"


def _residual(rows):
    E = dict(zip(ENERGIES, np.array(rows).T))
    stored = E["E_kinetic"] + E["E_spring"]
    residual = E["E_input"] - (stored - stored[0]) - E["E_viscous"] - E["E_friction"]
    scale = max(np.max(np.abs(values)) for values in E.values())
    return float(np.max(np.abs(residual)) / scale) if scale else 0.0


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu", help="the SteeringPendulum FMU (default: built from the installed model)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        fmu = args.fmu or build_fmu.build(tmp)
        slowest = 0.0
        print("| input | outcome | energy residual | worst step s | message |\n|---|---|---|---|---|")
        for label, parameters, step, n, M_ext, t0 in CASES:
            with FmuRunner(fmu) as runner:
                del runner.log[:]
                outcome, message, residual, worst = run_case(runner, parameters, step, n, M_ext, t0,
                                                             terminated="fmi2Terminate" in label)
            slowest = max(slowest, worst)
            shown = "" if residual is None else f"{residual:.1e}"
            print(f"| {label} | {outcome} | {shown} | {worst:.3f} | {message} |", flush=True)
        print(f"\nworst wall time of one fmi2DoStep: {slowest:.3f} s")


if __name__ == "__main__":
    main()
