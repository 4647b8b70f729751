"""Accuracy of identify's first guess (the equation error, no simulation) on measured records made outside the project.

The records are tests/measured_records.py's :func:`measured_set` (see
benchmarks/diagnose_confusion.py). For each, the guess is made with the
record's own effects free and the others held at 0 (what the fit of the
right model starts from), and its error is read as |ln(guess / truth)|:
the larger of J's and k's, and M_TS0's on the records with friction. A
guess within a factor e^0.5 = 1.65 leaves the fits near their basin; one
off by a factor 7 (2.0) or more sends them to a global search that may
not find it (the box of J and k spans a factor 3 about the guess).

Prints one line per record, then per quantity the median, the 90th
percentile, the largest error and how many records exceed 0.5 and 2.0.

    python benchmarks/guess_accuracy.py [--seeds 0 1] [--systems 8]
"""

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from measured_records import measured_set  # noqa: E402

from phaseplane.identification.estimate import equation_error_guess, prepare_fit_record  # noqa: E402


def log_error(guess, truth):
    """|ln(guess / truth)|, a guess at or below 0 counted at 1e-12 of the truth's unit."""
    return abs(math.log(max(guess, 1e-12) / truth))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1], help="seeds of the sets (default 0 1)")
    parser.add_argument("--systems", type=int, default=8, help="parameter sets per seed (default 8)")
    args = parser.parse_args()
    errors = {"J and k": [], "M_TS0": []}
    for seed in args.seeds:
        for i, record in enumerate(measured_set(seed, args.systems)):
            fixed = {} if record.truth["freeplay"].present else {"alpha_0": 0.0}
            friction = record.truth["dry_friction"].present
            if not friction:
                fixed.update(M_TK0=0.0, M_TS0=0.0)
            guess = equation_error_guess(prepare_fit_record(record.time, record.M, record.alpha), fixed)
            line = f"{seed} {i:3d} {record.name:24s}"
            errors["J and k"].append(max(log_error(guess[n], record.params[n]) for n in ("J", "k")))
            line += f" J and k {errors['J and k'][-1]:6.2f}"
            if friction:
                errors["M_TS0"].append(log_error(guess["M_TK0"] + guess["delta"], record.params["M_TS0"]))
                line += f"  M_TS0 {errors['M_TS0'][-1]:6.2f}"
            print(line, flush=True)
    print("\n|ln(guess / truth)|   records  median  90 %    max   > 0.5  > 2.0")
    for name, values in errors.items():
        v = np.array(values)
        print(f"{name:20s} {v.size:8d} {np.median(v):7.2f} {np.percentile(v, 90):5.2f} {v.max():6.2f} "
              f"{np.sum(v > 0.5):7d} {np.sum(v > 2.0):6d}")


if __name__ == "__main__":
    main()
