"""Damaged and degenerate records, each read as a user would: ``phaseplane analyze|identify|diagnose FILE.csv``.

Every record is written to a CSV file and given to the command in a
subprocess with a 60 s timeout. Each must end with a one-line message and
exit code 2, or an honest reading (exit 0), never an internal error, a
traceback or a hang. Prints, per record and command, the exit code, the
seconds, and the message or the reading; then the count of rows that are
neither (an internal error, more than one line on stderr, a timeout).

    python benchmarks/degenerate_records.py [--commands analyze identify diagnose] [--timeout 60]

The records are made here (closed forms: a linear oscillator's steady
response to a sine, sampled at 5 ms, white noise of 1 % of its amplitude),
then damaged: the issue's list (one outlier 1e308, 3 rows, alpha
identically 0, times near 1e300, a step of 1e-300 s, zero input with a
moving angle, a stuck wheel, NaN rows, duplicated and decreasing stamps, a
mostly-outlier record, a huge gap) and more (a gap of a day, noise in both
columns, a gap near the start, an angle in degrees). ``identify`` and ``diagnose`` run
with ``--no-progress``; their rows show the calls (diagnose) or the
residual (identify).
"""

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

DT, PERIODS, OMEGA = 5e-3, 20, 3.0
# The steady response of J a'' + mu a' + k a = sin(omega t), Table 1's J, mu, k: amplitude and lag.
GAIN, LAG = 1.0 / abs(complex(100.0 - 0.5 * OMEGA**2, 0.5 * OMEGA)), math.atan2(0.5 * OMEGA, 100.0 - 0.5 * OMEGA**2)


def clean(periods=PERIODS, dt=DT, omega=OMEGA, seed=0):
    """time, M_w, alpha of the steady response, with 1 % white noise."""
    t = np.arange(0.0, periods * 2 * math.pi / omega, dt)
    alpha = GAIN * np.sin(omega * t - LAG)
    alpha = alpha + 0.01 * GAIN * np.random.default_rng(seed).normal(size=t.size)
    return {"time": t, "M_w": np.sin(omega * t), "alpha": alpha}


def damaged(change):
    """A clean record changed by ``change(record)`` (which edits the dict in place or returns a new one)."""
    def make():
        record = clean()
        return change(record) or record
    return make


def _set(name, where, value):
    def change(record):
        record[name] = record[name].copy()
        record[name][where] = value
    return change


def _rows(keep):
    def change(record):
        mask = keep(record["time"])
        return {name: x[mask] for name, x in record.items()}
    return change


def _mostly_outliers(record):
    rng = np.random.default_rng(1)
    where = rng.choice(record["alpha"].size, int(0.6 * record["alpha"].size), replace=False)
    record["alpha"] = record["alpha"].copy()
    record["alpha"][where] += 20 * GAIN * rng.choice([-1.0, 1.0], where.size)


def _duplicated(record):
    return {name: np.insert(x, 500, x[500]) for name, x in record.items()}


def _decreasing(record):
    t = record["time"].copy()
    t[500], t[501] = t[501], t[500]
    return dict(record, time=t)


def _free_decay(record):
    t = record["time"]
    return dict(record, M_w=np.zeros(t.size), alpha=0.05 * np.exp(-0.5 * t) * np.cos(14.1 * t))


def _two_sines(record):
    t = record["time"]
    M = np.sin(OMEGA * t) + 0.5 * np.sin(math.sqrt(2) * OMEGA * t)
    return dict(record, M_w=M, alpha=GAIN * M)


def _huge_gap(seconds):
    def gapped(record):
        t = record["time"]
        far = dict(record, time=t + t[-1] + seconds)
        return {name: np.concatenate([record[name], far[name]]) for name in record}
    return gapped


def _rows_text(path, record, edit):
    """Write the record, then change its text with ``edit(lines)``."""
    write(path, record)
    lines = Path(path).read_text().splitlines()
    Path(path).write_text("\n".join(edit(lines)) + "\n")


RECORDS = {
    # the list
    "one outlier alpha = 1e308": damaged(_set("alpha", 1234, 1e308)),
    "3 rows": damaged(lambda r: {name: x[:3] for name, x in r.items()}),
    "alpha identically 0": damaged(lambda r: dict(r, alpha=np.zeros(r["time"].size))),
    "times near 1e300": damaged(lambda r: dict(r, time=1e300 * (1.0 + r["time"] * 1e-6))),
    "a step of 1e-300 s": damaged(lambda r: dict(r, time=r["time"] * 1e-298 / DT * 1e-2)),
    "zero input, moving angle": damaged(_free_decay),
    "a stuck wheel (alpha constant 0.004 rad)": damaged(lambda r: dict(r, alpha=np.full(r["time"].size, 0.004))),
    "NaN rows (10 of them)": damaged(lambda r: {name: np.where(np.isin(np.arange(x.size), np.arange(100, 1100, 100)),
                                                               np.nan, x) if name != "time" else x
                                                for name, x in r.items()}),
    "a duplicated row": damaged(_duplicated),
    "decreasing time stamps": damaged(_decreasing),
    "mostly outliers (60 % spikes)": damaged(_mostly_outliers),
    "a huge gap (1000 s between two halves)": damaged(_huge_gap(1000.0)),
    # more
    "a gap of a day between two halves": damaged(_huge_gap(86400.0)),
    "one row": damaged(lambda r: {name: x[:1] for name, x in r.items()}),
    "19 rows": damaged(lambda r: {name: x[:19] for name, x in r.items()}),
    "a burst of ten 1e308": damaged(_set("alpha", slice(2000, 2010), 1e308)),
    "inf in the moment": damaged(_set("M_w", 777, np.inf)),
    "alpha all NaN": damaged(lambda r: dict(r, alpha=np.full(r["time"].size, np.nan))),
    "a constant moment 1 N.m": damaged(lambda r: dict(r, M_w=np.ones(r["time"].size))),
    "two incommensurate sines in": damaged(_two_sines),
    "noise only, no response": damaged(lambda r: dict(r, alpha=np.random.default_rng(2).normal(0, 1e-3, r["time"].size))),
    "less than one forcing period": damaged(lambda r: {name: x[:300] for name, x in r.items()}),
    "an encoder flickering between two steps": damaged(lambda r: dict(
        r, alpha=(2 * math.pi / 4096) * (np.random.default_rng(3).uniform(size=r["time"].size) < 0.3))),
    "2 s missing mid-record": damaged(_rows(lambda t: (t < 20.0) | (t > 22.0))),
    "a clock at 1.7e9 s (Unix time)": damaged(lambda r: dict(r, time=1.7e9 + r["time"])),
    "moment and angle both pure noise": damaged(lambda r: dict(
        r, M_w=np.random.default_rng(4).normal(size=r["time"].size),
        alpha=np.random.default_rng(5).normal(0, 1e-3, r["time"].size))),
    "3 s missing after the first 0.5 s": damaged(_rows(lambda t: (t < 0.5) | (t > 3.5))),
    "an angle in degrees, not rad": damaged(lambda r: dict(r, alpha=np.degrees(r["alpha"]))),
}
# Records whose file, not values, is damaged: name -> edit of its lines.
TEXTS = {
    "header only": lambda lines: lines[:1],
    "a text value in a row": lambda lines: lines[:50] + [lines[50].rsplit(",", 1)[0] + ",abc"] + lines[51:],
    "an empty cell": lambda lines: lines[:50] + [lines[50].rsplit(",", 1)[0] + ","] + lines[51:],
    "no alpha column": lambda lines: [line.rsplit(",", 1)[0] for line in lines],
}


def write(path, record):
    with open(path, "w") as f:
        f.write(",".join(record) + "\n")
        f.writelines(",".join(repr(float(v)) for v in row) + "\n" for row in zip(*record.values()))


def run(command, path, timeout):
    """(exit code or "timeout", seconds, stderr's lines, stdout) of ``phaseplane command path``."""
    args = [sys.executable, "-m", "phaseplane", command, str(path)]
    if command in ("identify", "diagnose"):
        args.append("--no-progress")
    started = time.perf_counter()
    try:
        done = subprocess.run(args, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return "timeout", time.perf_counter() - started, [], ""
    return done.returncode, time.perf_counter() - started, done.stderr.strip().splitlines(), done.stdout


def summary(command, stdout):
    """The reading in a few words."""
    lines = stdout.strip().splitlines()
    if command == "analyze":
        return next((line.split(None, 2)[-1] for line in lines if line.startswith("Poincaré map")), "?")
    if command == "diagnose":  # each effect's call and the start of its reason
        effects = ("freeplay:", "dry friction:")
        calls = [line.split(" (confidence")[0][:60] for line in lines if line.startswith(effects)]
        return "; ".join(calls) or "?"
    return next((line for line in lines if line.startswith("residual rms")), lines[-1] if lines else "?")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--commands", nargs="+", default=["analyze", "identify", "diagnose"],
                        choices=["analyze", "identify", "diagnose"])
    parser.add_argument("--timeout", type=float, default=60.0, help="seconds per command (default 60)")
    args = parser.parse_args()
    bad = 0
    with tempfile.TemporaryDirectory() as folder:
        files = {}
        for i, (name, make) in enumerate(RECORDS.items()):
            files[name] = Path(folder) / f"record{i}.csv"
            with np.errstate(all="ignore"):
                write(files[name], make())
        for i, (name, edit) in enumerate(TEXTS.items()):
            files[name] = Path(folder) / f"text{i}.csv"
            _rows_text(files[name], clean(), edit)
        print(f"{'record':44s} {'command':9s} {'exit':>7s} {'s':>6s}  message or reading")
        for name, path in files.items():
            for command in args.commands:
                code, seconds, stderr, stdout = run(command, path, args.timeout)
                errors = [line for line in stderr if line.startswith("phaseplane: error")]
                warnings = [line for line in stderr if "warning" in line]
                if code == 0:
                    text = summary(command, stdout) + (f" [{len(warnings)} warning(s): {warnings[0][:70]}...]"
                                                       if warnings else "")
                else:
                    text = errors[0] if errors else (stderr[-1] if stderr else "")
                others = [line for line in stderr if line not in errors and line not in warnings]
                honest = (code == 0 or (code == 2 and len(errors) == 1)) and not others and \
                    "internal error" not in text
                bad += not honest
                print(f"{name[:44]:44s} {command:9s} {code!s:>7s} {seconds:6.1f}  {'' if honest else 'BAD '}"
                      f"{text[:150]}" + (f" (+{len(others)} other stderr lines)" if others else ""))
    print(f"\n{bad} of {len(files) * len(args.commands)} rows neither a one-line message nor an honest reading")
    return 1 if bad else 0


if __name__ == "__main__":
    os.environ.setdefault("PYTHONWARNINGS", "default")
    sys.exit(main())
