"""Cost of a study run's readings against its simulation, measured side by side.

A sweep, frequency-response or orbit run simulates with the FMU and then
reads the record with ``phaseplane.analysis.readings.analyze`` (omega and
the transient known, sampled at whole fractions of the period). This times
both, alternating, on default ``RunSettings`` runs of Table 1 at a few
forcing frequencies, and prints the medians and their ratio.

    python benchmarks/readings_cost.py [--fmu dist/SteeringPendulum.fmu] [--repeat 5]
"""

import argparse
import statistics
import time

import phaseplane
from phaseplane.analysis.readings import analyze
from phaseplane.fmi.driver import FmuRunner
from phaseplane.studies.runs import make_run
from phaseplane.studies.settings import N_HARMONICS, RunSettings

OMEGAS = (1.0, 5.0, 10.0, 14.0)  # rad/s: Table 1's, period-2 of variant 4, the example sweep's, resonance


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu", help="the SteeringPendulum FMU (default: the package's own)")
    parser.add_argument("--repeat", type=int, default=5, help="timings per frequency (default 5)")
    args = parser.parse_args()
    fmu = args.fmu or phaseplane.default_fmu()
    settings = RunSettings()
    print(f"RunSettings(): t_transient {settings.t_transient} s, {settings.periods} periods, "
          f"{settings.steps_per_period} steps per period")
    ratios = []
    with FmuRunner(fmu) as runner:
        for omega in OMEGAS:
            run = make_run({"omega": omega}, settings, guid="")
            n_transient, period, step = settings.timing(omega)
            simulate, read = [], []
            for _ in range(args.repeat):
                started = time.perf_counter()
                record = runner.run(run.parameters, t_stop=(n_transient + settings.periods) * period,
                                    step_size=step, outputs=("alpha", "M_w", "stuck"))
                simulate.append(time.perf_counter() - started)
                started = time.perf_counter()
                reading = analyze(record["time"], record["M_w"], record["alpha"], omega,
                                  t_transient=n_transient * period, noise_sigma=0.0, n_harmonics=N_HARMONICS,
                                  max_period=settings.max_period)
                read.append(time.perf_counter() - started)
            s, r = statistics.median(simulate), statistics.median(read)
            ratios.append(r / s)
            print(f"omega {omega:5.1f} rad/s: {record['time'].size:6d} samples, simulate {1e3 * s:7.1f} ms, "
                  f"read {1e3 * r:6.1f} ms, read/simulate {r / s:.3f} "
                  f"({reading['poincare']['classification']})")
    print(f"median read/simulate over the frequencies: {statistics.median(ratios):.3f}")


if __name__ == "__main__":
    main()
