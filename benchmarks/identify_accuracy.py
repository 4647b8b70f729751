"""Accuracy and cost of ``phaseplane identify`` on synthetic records at the paper's noise level, and on measured ones.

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

Then, with ``--measured``, records made as a rig makes them (tests/measured_records.py:
scipy's integration of the pendulum driven by a continuous sine or two sines,
sampled at omega*h = 0.02, 0.05, 0.1, 1 % white noise on the angle, and 3 %
on the moment column for the last ones): chi2/N at the true parameters with
the moment held over each step (the FMI rule, what identify did before) and
with the input model identify uses now, then identify's largest relative
error of J, mu, k, alpha_0, M_TK0, its chi2/N and seconds. Runs against an
older checkout too (no ``held`` keyword: its rule is the held one).

Run: ``.venv/bin/python benchmarks/identify_accuracy.py [--seeds 1 2] [--workers 1] [--measured]``
"""

import argparse
import inspect
import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from phaseplane.identification.design import design_input
from phaseplane.identification.estimate import identify
from phaseplane.identification.simulator import simulate_record
from phaseplane.noise import sigma_from_power

# identify's keyword for a record of held samples (older versions hold every record's samples).
HELD = {"held": True} if "held" in inspect.signature(identify).parameters else {}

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
    parser.add_argument("--measured", action="store_true", help="also the measured records (continuous input)")
    parser.add_argument("--no-table1", action="store_true", help="skip the Table 1 records")
    args = parser.parse_args()
    if not args.no_table1:
        table1(args)
    if args.measured:
        measured(args)


def table1(args):
    """The Table 1 records (held input, from the project's simulator)."""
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
        report = identify(t, M, alpha, workers=args.workers, **HELD)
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


MEASURED = {"J": 0.2, "mu": 0.3, "k": 200.0, "alpha_0": 0.01, "M_TK0": 0.3, "M_TS0": 0.4}


def measured(args):
    """Records of a continuous moment, sampled (tests/measured_records.py): chi2/N at the truth and identify's errors."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    import measured_records as mr

    try:
        from phaseplane.identification.input_model import input_model
        from phaseplane.identification.simulator import simulate_input
    except ImportError:  # an older version: only the held rule
        input_model = None
    omega = 0.8 * math.sqrt(MEASURED["k"] / MEASURED["J"])
    print("\nmeasured records (variant 4, 6 s from rest, 1 % white noise on alpha): chi2/N at the truth "
          "(+- sqrt(2/N)), held rule / input model; identify: largest relative error of J, mu, k, alpha_0, "
          "M_TK0, chi2/N of the fit, seconds")
    for two, omega_h, moment_noise in [(False, 0.02, 0), (False, 0.05, 0), (False, 0.1, 0), (True, 0.05, 0),
                                       (True, 0.1, 0), (False, 0.05, 0.03), (True, 0.05, 0.03)]:
        moment = (mr.two_sine((2.0, 1.0), (omega, 1.7 * omega), (0.0, 1.0)) if two else mr.sine(3.0, omega))
        true = mr.motion(MEASURED, moment, omega_h / omega, 6.0)
        rec = mr.measure(true, [mr.white(0.01)] + ([mr.moment_noise(moment_noise)] if moment_noise else []), seed=1)
        sigma2, n = (0.01 * rec.angle_amplitude) ** 2, rec.time.size
        r = simulate_record(MEASURED, rec.time, rec.M) - rec.alpha
        held = float(r @ r) / sigma2 / n
        modelled = math.nan
        if input_model is not None:
            r = simulate_input(MEASURED, input_model(rec.time, rec.M)) - rec.alpha
            modelled = float(r @ r) / sigma2 / n
        report = identify(rec.time, rec.M, rec.alpha, workers=args.workers)
        error = max(abs(report["estimates"][k] / MEASURED[k] - 1.0) for k in ("J", "mu", "k", "alpha_0", "M_TK0"))
        fit = report["residual_rms"] ** 2 / sigma2
        print(f"  {'two sines' if two else 'one sine '} omega*h {omega_h:<4g} M noise {100 * moment_noise:.0f} %: "
              f"N {n:5d}, chi2/N held {held:7.3f}, input model {modelled:6.3f} (+-{math.sqrt(2 / n):.3f}); identify "
              f"error {100 * error:6.2f} %, chi2/N {fit:6.3f}, {report['wall_s']:5.1f} s")


if __name__ == "__main__":
    main()
