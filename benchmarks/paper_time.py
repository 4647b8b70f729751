"""Wall time of the whole ``phaseplane paper`` command, this tree against another install, side by side.

Each round runs ``python -m phaseplane paper --out DIR`` once with this
tree's Python and once with the baseline's (``--baseline-python``, e.g. the
venv of a checkout of an older commit), alternately, so that both see the
same load; a first round, not counted, builds each install's default FMU into
its own cache and fills the operating system's file cache. Printed per
install: the wall time (best and median over the rounds: the whole command,
imports and worker start included) and the CPU seconds of the process and
its workers, then the ratios, the load average while it ran (a shared
machine: say so beside the numbers), whether both wrote the same records,
and the per-step cost of both default FMUs against the trivial pythonfmu FMU
(``benchmarks/fmu_step_cost.py``, side by side in one process)::

    python benchmarks/paper_time.py --baseline-python /tmp/old/.venv/bin/python [--rounds 3]

For a checkout of d763da9: ``git worktree add /tmp/old d763da9 && cd /tmp/old
&& python3 -m venv .venv && .venv/bin/pip install -e .``.
"""

import argparse
import hashlib
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
DEFAULT_FMU = "from phaseplane.fmi.default_fmu import default_fmu; print(default_fmu())"


def run_paper(python, out, env):
    """One ``phaseplane paper`` by ``python`` into ``out``: (wall s, CPU s of it and its workers)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    started = time.perf_counter()
    done = subprocess.run([python, "-m", "phaseplane", "paper", "--out", str(out)], env=env,
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    wall = time.perf_counter() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        sys.exit(f"{python} -m phaseplane paper failed ({done.returncode}):\n{done.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def records_digest(out):
    """SHA-256 over the CSV records the paper wrote (names and bytes)."""
    digest = hashlib.sha256()
    for path in sorted(Path(out).glob("*.csv")):
        digest.update(path.name.encode() + path.read_bytes())
    return digest.hexdigest()[:16]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline-python", required=True,
                        help="the Python of the other install (its phaseplane is timed)")
    parser.add_argument("--rounds", type=int, default=3, help="timed rounds (default 3)")
    parser.add_argument("--step-rounds", type=int, default=5, help="rounds of fmu_step_cost.py (default 5)")
    args = parser.parse_args()
    installs = {"this tree": sys.executable, "baseline": args.baseline_python}
    with tempfile.TemporaryDirectory(prefix="paper-time-") as tmp:
        # each install builds its own default FMU, once, into a cache of its own
        envs = {name: {**os.environ, "PHASEPLANE_CACHE": str(Path(tmp, "cache", name.split()[0]))} for name in installs}
        times = {name: [] for name in installs}
        loads = []
        for round_ in range(args.rounds + 1):
            for name, python in installs.items():
                out = Path(tmp, name.split()[0])
                loads.append(os.getloadavg()[0])
                result = run_paper(python, out, envs[name])
                if round_:  # the first round builds the FMUs and warms the caches
                    times[name].append(result)
        digests = {name: records_digest(Path(tmp, name.split()[0])) for name in installs}
        fmus = {name: subprocess.run([python, "-c", DEFAULT_FMU], env=envs[name], check=True, text=True,
                                     capture_output=True).stdout.strip() for name, python in installs.items()}

        print(f"phaseplane paper, {args.rounds} rounds side by side (load average 1 min: "
              f"{min(loads):.1f} to {max(loads):.1f} on {os.cpu_count()} cores)")
        print(f"{'install':<10} {'wall best s':>12} {'wall median s':>14} {'CPU median s':>13}  python")
        summary = {}
        for name, python in installs.items():
            walls, cpus = zip(*times[name])
            summary[name] = min(walls), statistics.median(walls), statistics.median(cpus)
            print(f"{name:<10} {summary[name][0]:12.2f} {summary[name][1]:14.2f} {summary[name][2]:13.2f}  {python}")
        this, base = summary["this tree"], summary["baseline"]
        print(f"ratio this/baseline: wall best {this[0] / base[0]:.2f}, wall median {this[1] / base[1]:.2f}, "
              f"CPU {this[2] / base[2]:.2f}")
        same = digests["this tree"] == digests["baseline"]
        print(f"records (the CSVs): {'the same bytes' if same else 'DIFFERENT'} "
              f"({digests['this tree']} / {digests['baseline']})")
        print("\nper-step cost, both default FMUs (benchmarks/fmu_step_cost.py; baseline first):", flush=True)
        subprocess.run([sys.executable, str(HERE / "fmu_step_cost.py"), "--rounds", str(args.step_rounds),
                        "--fmu", fmus["baseline"], "--fmu", fmus["this tree"]], check=True)


if __name__ == "__main__":
    main()
