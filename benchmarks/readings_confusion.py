"""Confusion table of the Poincaré-map reading on records of known kind.

Reads every record of tests/analysis/known_records.py as a user would
(``phaseplane.analyze(time, M, alpha)``: no omega, no transient, no noise
level given), prints one line per record and the table of kinds (rows)
against readings (columns).

    python benchmarks/readings_confusion.py [--fmu dist/SteeringPendulum.fmu]
"""

import argparse
import sys
import time
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "analysis"))

from known_records import RECORDS  # noqa: E402

import phaseplane  # noqa: E402

KINDS = ("period-1", "period-2", "period-3", "quasi-periodic", "chaotic", "undetermined")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu", help="the SteeringPendulum FMU (default: the package's own)")
    args = parser.parse_args()
    fmu = args.fmu or phaseplane.default_fmu()
    table, right, seconds = Counter(), 0, 0.0
    for name, (kind, make) in RECORDS.items():
        record = make(fmu)
        started = time.perf_counter()
        readings = phaseplane.analyze(record["time"], record["M"], record["alpha"])
        seconds += time.perf_counter() - started
        reading = readings["poincare"]["classification"]
        table[kind, reading if reading in KINDS else "other"] += 1
        right += reading == kind
        print(f"{'ok ' if reading == kind else 'BAD'} {name:42s} {kind:15s} -> {reading:15s} "
              f"omega {readings['omega']:.6g} t_transient {readings['t_transient']:.4g} s "
              f"sigma {readings['noise_sigma']:.2g} K {readings['chaos_01']} "
              f"{readings['poincare']['reason'][:60]}")
    columns = (*KINDS, "other")
    print("\n" + "kind / reading".ljust(16) + "".join(f"{c:>16s}" for c in columns))
    for kind in KINDS:
        print(f"{kind:16s}" + "".join(f"{table[kind, c]:16d}" for c in columns))
    print(f"\n{right} of {len(RECORDS)} records read right; analyze took {seconds:.1f} s in all")
    return 0 if right == len(RECORDS) else 1


if __name__ == "__main__":
    sys.exit(main())
