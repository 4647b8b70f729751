"""Sweep throughput on Dask: runs per second with 1 and 2 worker processes, measured side by side.

    python benchmarks/sweep_throughput.py [--fmu FILE.fmu] [--runs 16] [--rounds 4]

Each round times the same set of runs on a 1-worker and a 2-worker
LocalCluster, started once each beforehand (start-up is not throughput), so
that both see the same load of a shared machine; the speed-up is the ratio of
the medians. A few untimed runs first load each worker's FMU instance (the
per-worker cache; on Dask the FMU is first sent to the workers, once per
client), so only runs are timed. Each timed sweep writes its result store as
a user's does (lock, parts, CSV). Variant 4 at Table 1, forced at
omega = 10 rad/s, the default RunSettings. The load average is printed
before and after: other processes on the cores lower the speed-up.

Beside it, in the same rounds, the same runs on a plain process pool of 1 and
2 processes (no Dask, no result files): the speed-up this machine gives to
two processes of this work, the ceiling for the Dask figure.
"""

import argparse
import multiprocessing
import os
import statistics
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor

from phaseplane.fmi.default_fmu import resolve_fmu
from phaseplane.studies.cluster import dask_client
from phaseplane.studies.runners import fmu_guid
from phaseplane.studies.runs import execute, make_run, run_task, task_fmu
from phaseplane.studies.settings import RunSettings
from phaseplane.studies.sweep import ResultStore, Sweep, run_sweep

# The default run: 40 s of transient, 20 steady periods, 64 steps per period.
SETTINGS = RunSettings()


def runs(n, guid):
    """``n`` distinct runs: freeplay from 0 to 0.02 rad."""
    values = [0.02 * i / max(n - 1, 1) for i in range(n)]
    return [make_run({"Omega": 10.0, "Luz": v}, SETTINGS, guid, {"Luz": v}) for v in values]


def throughput(client, batch, path, out_dir):
    """Runs per second of ``batch`` on ``client``, through the sweep's own path (results written)."""
    start = time.perf_counter()
    run_sweep(Sweep(batch, ["Luz"], []), path, ResultStore(out_dir, ["Luz"]), client)
    return len(batch) / (time.perf_counter() - start)


def pool_throughput(pool, batch, path):
    """Runs per second of ``batch`` on a process pool, the same task without Dask or result files."""
    start = time.perf_counter()
    list(pool.map(run_task, batch, [str(path)] * len(batch)))
    return len(batch) / (time.perf_counter() - start)


def _report(label, rates):
    one, two = statistics.median(rates[1]), statistics.median(rates[2])
    print(f"{label}: 1 worker {one:.2f} runs/s, 2 workers {two:.2f} runs/s, speed-up {two / one:.2f} "
          f"(per round: {', '.join(f'{b / a:.2f}' for a, b in zip(rates[1], rates[2]))})")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu", help="the FMU (default: the package's own)")
    parser.add_argument("--runs", type=int, default=16, help="runs per measurement (default 16)")
    parser.add_argument("--rounds", type=int, default=4, help="measurements per worker count (default 4)")
    args = parser.parse_args()
    path = resolve_fmu(args.fmu)
    batch = runs(args.runs, fmu_guid(path))
    rates, pool_rates = {1: [], 2: []}, {1: [], 2: []}
    print(f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f} before", flush=True)
    spawn = multiprocessing.get_context("spawn")  # not fork: this process runs Dask's threads
    with dask_client(n_workers=1) as one, dask_client(n_workers=2) as two, tempfile.TemporaryDirectory() as tmp, \
            ProcessPoolExecutor(1, mp_context=spawn) as pool_one, ProcessPoolExecutor(2, mp_context=spawn) as pool_two:
        clients, pools = {1: one, 2: two}, {1: pool_one, 2: pool_two}
        for n, client in clients.items():  # warm-up: each worker loads its FMU
            list(execute(batch[:2 * n], run_task, client, fmu=task_fmu(path, client)))
            pool_throughput(pools[n], batch[:2 * n], path)
        for i in range(args.rounds):
            for n, client in clients.items():
                rates[n].append(throughput(client, batch, path, f"{tmp}/{n}-{i}"))
                pool_rates[n].append(pool_throughput(pools[n], batch, path))
                print(f"round {i + 1}: {n} worker{'s' * (n > 1)}: {rates[n][-1]:6.2f} runs/s on Dask, "
                      f"{pool_rates[n][-1]:6.2f} on a process pool", flush=True)
    print(f"load average {os.getloadavg()[0]:.2f} after")
    _report("median on Dask", rates)
    _report("median on a process pool (no Dask, the machine's ceiling)", pool_rates)
    print("Dask against the process pool: " + ", ".join(
        f"{n} worker{'s' * (n > 1)} {statistics.median(rates[n]) / statistics.median(pool_rates[n]):.2f}"
        for n in rates))


if __name__ == "__main__":
    main()
