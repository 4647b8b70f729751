"""Accuracy and cost of ``phaseplane identify`` on synthetic records at the paper's noise level.

For each noise seed: Table 1 parameters (with M_TS0 = 0.25 N.m so that static
friction is distinct), the input of :func:`phaseplane.identification.design.design_input`
(multi-sine from 0.25 to 3 omega_0 under an amplitude staircase, seed 0),
sampled at Ts = 1 ms and held over each step, 10 s long; alpha plus white
noise of power np = 5e-10 rad^2/Hz (sigma = sqrt(np/Ts) = 7.1e-4 rad). All
six parameters and the initial state are estimated. Prints the relative error
of each estimate, whether the truth lies in its 95 % interval, and the wall
time (``wall_s``), also in units of one simulation of the record by the FMU
through fmpy (``FmuRunner``, timed first, in a child process, beside the
compiled simulator the identification runs).

Run: ``.venv/bin/python benchmarks/identify_accuracy.py [--seeds 1 2] [--workers 1]``
"""

import argparse
import json
import subprocess
import sys
import time

import numpy as np

from phaseplane.identification.design import design_input
from phaseplane.identification.estimate import identify
from phaseplane.identification.simulator import simulate_record
from phaseplane.noise import sigma_from_power

TRUE = {"J": 0.5, "mu": 0.5, "k": 100.0, "alpha_0": 0.01, "M_TK0": 0.2, "M_TS0": 0.25}
TARGET = {"J": 0.02, "mu": 0.02, "k": 0.02, "alpha_0": 0.10, "M_TK0": 0.10, "M_TS0": 0.10}
STEP, DURATION, POWER = 1e-3, 10.0, 5e-10


# Times one FMU simulation of the record through FmuRunner, in a child process (the FMU's own
# interpreter state, as a user's tool would have it).
_FMU_TIMING = """
import json, sys, time, numpy as np
from phaseplane.fmi.default_fmu import default_fmu
from phaseplane.fmi.driver import FmuRunner
params, t_stop, step, M = json.loads(sys.stdin.read())
with FmuRunner(default_fmu()) as runner:
    clock = time.perf_counter()
    runner.run({**params, "M_w0": 0.0}, t_stop=t_stop, step_size=step, M_ext=np.array(M), outputs=("alpha",))
    print(time.perf_counter() - clock)
"""


def time_simulators(t, M):
    """Seconds of one simulation of the record: compiled in process, and the FMU through fmpy."""
    simulate_record(TRUE, t, M)  # compiled (or loaded from the cache) before it is timed
    clock = time.perf_counter()
    simulate_record(TRUE, t, M)
    compiled = time.perf_counter() - clock
    done = subprocess.run([sys.executable, "-c", _FMU_TIMING], capture_output=True, text=True,
                          input=json.dumps([TRUE, float(t[-1]), STEP, M[:-1].tolist()]))
    if not done.stdout.strip():
        raise RuntimeError(f"timing the FMU failed: {done.stderr.strip()}")
    return compiled, float(done.stdout.split()[0])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2], help="noise seeds")
    parser.add_argument("--workers", type=int, default=1)
    args = parser.parse_args()
    t, M = design_input(DURATION, STEP, seed=0)
    compiled, fmu = time_simulators(t, M)
    print(f"one simulation of the record ({t.size - 1} steps): compiled in process {1e3 * compiled:.1f} ms "
          f"({1e6 * compiled / (t.size - 1):.2f} us/step), FMU via FmuRunner {fmu:.2f} s "
          f"({1e6 * fmu / (t.size - 1):.1f} us/step)")
    clean = simulate_record(TRUE, t, M)
    sigma = sigma_from_power(POWER, STEP)
    print(f"record {DURATION} s at Ts = {STEP} s, noise sigma = {sigma:.3g} rad, max|alpha| = "
          f"{np.max(np.abs(clean)):.3g} rad; targets: k, J, mu 2 %, alpha_0, M_TK0, M_TS0 10 %")
    for seed in args.seeds:
        alpha = clean + np.random.default_rng(seed).normal(0.0, sigma, t.size)
        report = identify(t, M, alpha, workers=args.workers)
        wall = report["wall_s"]
        stages = report["stages"]
        print(f"\nnoise seed {seed}: wall {wall:.1f} s = {wall / fmu:.1f} FMU simulations of the record "
              f"(global {stages['global']['seconds']:.1f} s, "
              f"{stages['global']['evaluations']} runs of {stages['global']['window']:.1f} s; local "
              f"{stages['local']['seconds']:.1f} s, {stages['local']['evaluations']} runs + "
              f"{stages['local']['jacobians']} Jacobians; M_TS0 profile {stages['profile']['seconds']:.1f} s, "
              f"{stages['profile']['points']} points, {stages['profile']['evaluations']} runs), residual rms "
              f"{report['residual_rms']:.3g} rad")
        for name, true in TRUE.items():
            value, (low, high) = report["estimates"][name], report["ci95"][name] or (np.nan, np.nan)
            error = value / true - 1.0
            print(f"  {name:8s} {value:10.5g}  error {100 * error:+7.3f} %  (target {100 * TARGET[name]:.0f} %: "
                  f"{'ok' if abs(error) <= TARGET[name] else 'MISSED'})  95 % [{low:.5g}, {high:.5g}] "
                  f"{'contains' if low <= true <= high else 'MISSES'} the truth")
        for warning in report["warnings"]:
            print(f"  warning: {warning}")


if __name__ == "__main__":
    main()
