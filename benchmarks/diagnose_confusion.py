"""Confusion table, calibration and cost of ``diagnose`` on measured records made outside the project.

The records are tests/measured_records.py's :func:`measured_set`: the
pendulum of SPEC.md eq. (14) driven from rest by a continuous moment (one
sine, or two at an incommensurate ratio), integrated by scipy with its own
event location, sampled at 0.5-5 ms (omega_0*h up to 0.1), over parameter
sets unlike Table 1 in the paper's four variants, read through sensors:
white and AR(1) noise on the angle, 12-bit encoders, 1-5 % noise on the
moment column, gaps, outliers, all of them at once. Each record is
diagnosed as a user would (``phaseplane.diagnose(t, M, alpha)``).

The truth of each effect is the record's: present or absent, and its size
over the record's resolution (a tenth of the angle's amplitude for
alpha_0, 5 % of the moment's for M_TK0). A call is right when it says
present for a present effect, or absent for an effect that is absent or
below the resolution (what "absent" claims: nothing the record resolves;
those are counted apart); wrong when it says present for an absent effect,
or absent for one above the resolution; an internal error counts wrong for
both effects. Undecided is never wrong, and counted with its reason.

Prints one line per record, then per effect the table of truth (rows:
present above and below the resolution, absent) against the call (present,
absent, undecided), the wrong calls, the undecided by reason; the
calibration (the calls at confidence >= 0.99 and their share right, and
coarser bins); and the median seconds per record against one FMU
simulation of the same record (its moment as the FMU's input, through
fmpy, in this process), timed side by side in the same run, and their
ratio (the issue's target: <= 10).

    python benchmarks/diagnose_confusion.py [--seed 0] [--systems 8] [--max-samples 12000] [--only 3 17]

The machine may be shared: the ratio is the number to read, not the seconds.
"""

import argparse
import statistics
import sys
import time
from collections import Counter
from pathlib import Path


sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from measured_records import measured_set  # noqa: E402

import phaseplane  # noqa: E402

EFFECTS = ("freeplay", "dry_friction")
CALLS = {True: "present", False: "absent", None: "undecided"}
# The undecided calls' reasons, by a phrase of each.
REASONS = {"below the record's resolution": "effect below the resolution", "did not converge": "fits not converged",
           "misfit": "misfit of the best model", "bounds": "interval wider than the resolution",
           "weak evidence": "weak evidence", "one side of 0": "angle on one side of 0",
           "inside the fitted freeplay": "inside the freeplay",
           "never meets a spring": "inside the freeplay", "no influence": "no influence",
           "hardly responds": "no response", "does not move": "no response"}
CONFIDENT = 0.99
BINS = (0.0, 0.9, 0.99, 1.0)


def fmu_seconds(record):
    """Seconds of one FMU simulation of the record: its system from rest, its sampled moment as the input."""
    h = record.sample_time
    steps = record.clean_time.size - 1
    clock = time.perf_counter()
    phaseplane.simulate(t_stop=steps * h, step=h, M_ext=record.clean_M[:steps], outputs=("alpha",), M_w0=0.0,
                        **record.params)
    return time.perf_counter() - clock


def outcome(truth, call):
    """"right", "wrong" or "undecided" of a call on an effect of truth ``truth`` (measured_records.Effect)."""
    if call == "undecided":
        return "undecided"
    if call == "present":
        return "right" if truth.present else "wrong"
    return "wrong" if truth.present and truth.size >= 1.0 else "right"


def row(truth):
    if not truth.present:
        return "absent"
    return "present" if truth.size >= 1.0 else "present < resolution"


def reason_of(text):
    return next((label for phrase, label in REASONS.items() if phrase in text), text[:40])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0, help="seed of the set (default 0)")
    parser.add_argument("--systems", type=int, default=8, help="parameter sets, each in the four variants (default 8)")
    parser.add_argument("--max-samples", type=int, default=12000, help="samples per record at most (default 12000)")
    parser.add_argument("--only", type=int, nargs="+", help="the records of these indices only")
    parser.add_argument("--workers", type=int, help="processes of diagnose (default: diagnose's, one per model "
                                                     "up to the CPU count)")
    args = parser.parse_args()
    records = measured_set(args.seed, args.systems, max_samples=args.max_samples)
    chosen = [(i, r) for i, r in enumerate(records) if not args.only or i in args.only]
    tables = {effect: {name: Counter() for name in ("present", "present < resolution", "absent")} for effect in EFFECTS}
    undecided, wrong, scored, seconds, fmu = {e: Counter() for e in EFFECTS}, [], [], [], []
    fmu_seconds(chosen[0][1])  # the FMU built and loaded once, before anything is timed
    for i, record in chosen:
        fmu.append(fmu_seconds(record))
        clock = time.perf_counter()
        try:
            report = phaseplane.diagnose(record.time, record.M, record.alpha, workers=args.workers)
        except ValueError as e:
            report = {"error": f"refused: {e}"}
        except Exception as e:  # an internal error: wrong for both effects
            report = {"error": f"{type(e).__name__}: {e}"}
        seconds.append(time.perf_counter() - clock)
        marks = []
        for effect in EFFECTS:
            truth = record.truth[effect]
            if "error" in report:
                call, confidence, reason, result = "error", None, report["error"], "wrong"
            else:
                found = report["evidence"][effect]
                call, confidence, reason = found["call"], report["confidence"][effect], found["reason"]
                result = outcome(truth, call)
            tables[effect][row(truth)][call if call != "error" else "undecided"] += 1
            if result == "undecided":
                undecided[effect][reason_of(reason)] += 1
            else:
                scored.append((confidence or 0.0, result == "right"))
            if result == "wrong":
                wrong.append(f"{record.name} {effect}: {call} (confidence {confidence}) for truth "
                             f"{row(truth)} (size {truth.size:.2f}): {reason}")
            sure = "" if confidence is None else f" {confidence:.3f}"
            marks.append(f"{effect} {'+' if truth.present else '-'}{truth.size:.2f} {call}{sure}"
                         f"{' WRONG' if result == 'wrong' else ''}")
        print(f"{i:3d} {record.name:24s} {record.time.size:6d} {', '.join(marks):70s} {seconds[-1]:6.1f} s "
              f"(FMU {fmu[-1]:.2f} s)", flush=True)
    for effect in EFFECTS:
        print(f"\n{effect}: truth \\ call        present  absent  undecided")
        for name, counts in tables[effect].items():
            print(f"  {name:22s} {counts['present']:8d} {counts['absent']:7d} {counts['undecided']:10d}")
        print(f"  undecided: {', '.join(f'{n} {why}' for why, n in undecided[effect].most_common()) or 'none'}")
    print(f"\nwrong calls: {len(wrong)}")
    for line in wrong:
        print(f"  {line}")
    confident = [right for confidence, right in scored if confidence >= CONFIDENT]
    share = f"{100 * sum(confident) / len(confident):.1f} % right" if confident else "none"
    print(f"\ncalibration: {len(confident)} calls at confidence >= {CONFIDENT}: {share}")
    for low, high in zip(BINS, BINS[1:]):
        inside = [right for confidence, right in scored if low <= confidence < high or confidence == high == 1.0]
        if inside:
            print(f"  confidence in [{low}, {high}{']' if high == 1.0 else ')'}: {len(inside)} calls, "
                  f"{100 * sum(inside) / len(inside):.1f} % right")
    ratios = [s / f for s, f in zip(seconds, fmu)]
    print(f"\nmedian {statistics.median(seconds):.2f} s per record (min {min(seconds):.2f}, max {max(seconds):.2f}); "
          f"one FMU simulation of the record: median {statistics.median(fmu):.3f} s; ratio of the medians "
          f"{statistics.median(seconds) / statistics.median(fmu):.1f}, median ratio {statistics.median(ratios):.1f} "
          f"(target <= 10; timed side by side on this machine, which may be loaded)")
    return 1 if wrong else 0


if __name__ == "__main__":
    sys.exit(main())
