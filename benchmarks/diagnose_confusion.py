"""Confusion table and cost of ``phaseplane diagnose`` on a set of noisy synthetic records.

The test set: five parameter sets (Table 1 and four others: stiffer, softer,
light and heavy friction), each as the paper's four variants (1 linear, 2
freeplay only, 3 dry friction only, 4 both), each forced from rest by one
sine at two frequencies drawn between 0.3 and 0.8 omega_0 (seeded): 40
records of 10 s at Ts = 1 ms, simulated by the FMU through fmpy (in a fresh
process) with the record's moment held over each step, alpha plus white
noise of the paper's power np = 5e-10 rad^2/Hz at that sample time
(sigma = sqrt(np/Ts)). Prints one line per record (truth, calls, seconds)
and, for each effect, the table of truth (present / absent) against the call
(present / absent / undecided); a wrong call (present for absent or absent
for present) is counted apart. Then the median seconds per record.

Run: ``.venv/bin/python benchmarks/diagnose_confusion.py [--seed 0] [--workers 1] [--only SET]``
"""

import argparse
import math
import statistics
import time

import numpy as np

from phaseplane.fmi.default_fmu import default_fmu
from phaseplane.fmi.fresh_process import run_isolated
from phaseplane.identification.diagnose import diagnose
from phaseplane.noise import sigma_from_power

PARAMETER_SETS = {
    "table1": {"J": 0.5, "mu": 0.5, "k": 100.0, "alpha_0": 0.01, "M_TK0": 0.2, "M_TS0": 0.25, "M_w0": 1.0},
    "stiff": {"J": 0.3, "mu": 0.4, "k": 200.0, "alpha_0": 0.005, "M_TK0": 0.15, "M_TS0": 0.2, "M_w0": 1.5},
    "soft": {"J": 0.8, "mu": 0.8, "k": 60.0, "alpha_0": 0.015, "M_TK0": 0.1, "M_TS0": 0.12, "M_w0": 0.6},
    "light_friction": {"J": 0.5, "mu": 0.3, "k": 100.0, "alpha_0": 0.004, "M_TK0": 0.05, "M_TS0": 0.06,
                       "M_w0": 1.0},
    "heavy_friction": {"J": 0.4, "mu": 0.6, "k": 120.0, "alpha_0": 0.008, "M_TK0": 0.4, "M_TS0": 0.5, "M_w0": 1.2},
}
# The paper's variants: the effects each switches off.
VARIANTS = {1: ("alpha_0", "M_TK0", "M_TS0"), 2: ("M_TK0", "M_TS0"), 3: ("alpha_0",), 4: ()}
STEP, DURATION, POWER, FREQUENCIES = 1e-3, 10.0, 5e-10, 2
CALLS = {True: "present", False: "absent", None: "undecided"}


def test_set(seed=0, only=None):
    """The records' definitions: (name, model parameters, forcing omega in rad/s, noise seed)."""
    rng = np.random.default_rng(seed)
    records = []
    for set_name, values in PARAMETER_SETS.items():
        omega_0 = math.sqrt(values["k"] / values["J"])
        ratios = rng.uniform(0.3, 0.8, FREQUENCIES)
        if only and set_name != only:
            continue
        for variant, off in VARIANTS.items():
            for j, ratio in enumerate(ratios):
                params = {name: (0.0 if name in off else value) for name, value in values.items()}
                records.append((f"{set_name} v{variant} r{ratio:.2f}", params, ratio * omega_0,
                                1000 * variant + j))
    return records


def simulate(records):
    """Noise-free (t, M, alpha) of each record, from the FMU in a fresh process."""
    t = STEP * np.arange(round(DURATION / STEP) + 1)
    runs, inputs = [], []
    for _, params, omega, _ in records:
        M = params["M_w0"] * np.sin(omega * t)
        model = {name: value for name, value in params.items() if name != "M_w0"}
        runs.append({"parameters": {**model, "M_w0": 0.0}, "t_stop": t[-1], "step_size": STEP,
                     "M_ext": (t[:-1], M[:-1]), "outputs": ("alpha",)})
        inputs.append(M)
    return t, inputs, [result["alpha"] for result in run_isolated(default_fmu(), runs)]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0, help="seed of the forcing frequencies")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--only", choices=list(PARAMETER_SETS), help="one parameter set")
    args = parser.parse_args()
    records = test_set(args.seed, args.only)
    t, inputs, clean = simulate(records)
    sigma = sigma_from_power(POWER, STEP)
    print(f"{len(records)} records of {DURATION} s at Ts = {STEP} s, noise sigma = {sigma:.3g} rad")
    tables = {effect: {truth: dict.fromkeys(CALLS.values(), 0) for truth in ("present", "absent")}
              for effect in ("freeplay", "dry_friction")}
    seconds = []
    for (name, params, _, noise_seed), M, alpha in zip(records, inputs, clean):
        noisy = alpha + np.random.default_rng(noise_seed).normal(0.0, sigma, alpha.size)
        clock = time.perf_counter()
        report = diagnose(t, M, noisy, workers=args.workers)
        seconds.append(time.perf_counter() - clock)
        truth = {"freeplay": params["alpha_0"] > 0.0, "dry_friction": params["M_TK0"] > 0.0}
        marks = []
        for effect, table in tables.items():
            call = CALLS[report[effect]]
            table["present" if truth[effect] else "absent"][call] += 1
            wrong = call != "undecided" and (call == "present") != truth[effect]
            marks.append(f"{effect} {call}{' WRONG' if wrong else ''}")
        print(f"{name:28s} {', '.join(marks):55s} {seconds[-1]:5.1f} s  max|alpha| {np.max(np.abs(alpha)):.3g}")
        for warning in report["warnings"]:
            print(f"    warning: {warning}")
    for effect, table in tables.items():
        print(f"\n{effect}: truth \\ call   present  absent  undecided")
        for truth, row in table.items():
            print(f"  {truth:16s} {row['present']:9d} {row['absent']:7d} {row['undecided']:10d}")
        wrong = table["present"]["absent"] + table["absent"]["present"]
        print(f"  wrong calls: {wrong}")
    print(f"\nmedian {statistics.median(seconds):.1f} s per record (min {min(seconds):.1f}, max {max(seconds):.1f})")


if __name__ == "__main__":
    main()
