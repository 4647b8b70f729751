"""The compiled simulator of a record against the FMU (agreement) and against the Pendulum loop (speed).

Agreement: every record of the diagnose benchmark's test set (five parameter
sets x four variants x two forcing frequencies, 10 s at 1 ms, from rest), run
through the FMU with fmpy (in a fresh process, the record's moment held
over each step) and by :func:`phaseplane.identification.simulator.simulate_record`;
prints the largest |d alpha| per variant and over the set, against the FMU
stepped from each sample time to the next (the simulator's own rule) and
against ``FmuRunner``'s fixed step (its communication points t0 + i*h differ
from the record's times in the last bit, which the chaotic records amplify).

Speed: seconds per sample of the same records by the in-process loop the
identification used before (a :class:`phaseplane.model.model.Pendulum`
stepped once per sample, the input set before each step) and by the
compiled simulator, timed side by side, alternating, best of several
rounds, so that the ratio survives a shared machine.

Run: ``.venv/bin/python benchmarks/fast_simulator.py [--rounds 5]``
"""

import argparse
import pickle
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from diagnose_confusion import FREQUENCIES, VARIANTS, simulate, test_set

from phaseplane.fmi.default_fmu import default_fmu
from phaseplane.identification.simulator import PARAMETER_NAMES, simulate_record
from phaseplane.model.model import Pendulum

# The FMU through fmpy stepped from each sample time to the next, the input set before each step,
# in a child process: alpha at every sample of each (parameters, t, M).
_AT_RECORD_TIMES = """
import pickle, sys
from phaseplane.fmi.driver import FmuRunner
fmu, runs = pickle.loads(open(sys.argv[1], "rb").read())
angles = []
with FmuRunner(fmu) as runner:
    alpha = [runner.variables["alpha"].valueReference]
    for params, t, M in runs:
        runner.start({**params, "M_w0": 0.0})
        runner.set("M_ext", M[0])
        angles.append([runner.fmu.getReal(alpha)[0]])
        for i in range(1, len(t)):
            runner.set("M_ext", M[i - 1])
            runner.step(t[i - 1], t[i] - t[i - 1])
            angles[-1].append(runner.fmu.getReal(alpha)[0])
open(sys.argv[1], "wb").write(pickle.dumps(angles))
"""


def fmu_at_record_times(records, t, inputs):
    """alpha of each record by the FMU, stepped at the record's own sample times (fresh process)."""
    with tempfile.TemporaryDirectory() as folder:
        exchange = Path(folder) / "exchange.pickle"
        exchange.write_bytes(pickle.dumps((str(default_fmu()), [(params, t.tolist(), M.tolist())
                                                                for (_, params, _, _), M in zip(records, inputs)])))
        subprocess.run([sys.executable, "-c", _AT_RECORD_TIMES, str(exchange)], check=False)
        return [np.array(alpha) for alpha in pickle.loads(exchange.read_bytes())]


def pendulum_loop(params, t, M):
    """The angle at the record times by stepping a Pendulum once per sample (the former simulator)."""
    pendulum = Pendulum()
    for name in PARAMETER_NAMES:
        pendulum.set(name, params[name])
    pendulum.set("M_w0", 0.0)
    pendulum.set("M_ext", M[0])
    pendulum.initialize(t[0])
    alpha = np.empty(t.size)
    alpha[0] = pendulum.get("alpha")
    times, moments = t.tolist(), M.tolist()
    for i in range(1, t.size):
        pendulum.set("M_ext", moments[i - 1])
        pendulum.do_step(times[i - 1], times[i] - times[i - 1])
        alpha[i] = pendulum.get("alpha")
    return alpha


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5, help="timing rounds (best kept)")
    args = parser.parse_args()
    records = test_set()
    t, inputs, fixed_step = simulate(records)
    own_times = fmu_at_record_times(records, t, inputs)
    worst = {}
    for (name, params, _, _), M, fmu, fmu_own in zip(records, inputs, fixed_step, own_times):
        compiled = simulate_record(params, t, M)
        variant = worst.setdefault(name.split()[1], [0.0, 0.0])
        variant[0] = max(variant[0], float(np.max(np.abs(compiled - fmu_own))))
        variant[1] = max(variant[1], float(np.max(np.abs(compiled - fmu))))
    print(f"agreement with the FMU through fmpy, {len(records)} records of {t.size} samples, max |d alpha| (rad):")
    print(f"  {'':10s} {'FMU stepped at the record times':>32s} {'FMU at a fixed step (FmuRunner)':>32s}")
    for variant, (own, fixed) in sorted(worst.items()):
        print(f"  variant {variant[1]:2s} {own:32.2e} {fixed:32.2e}")
    print(f"  all        {max(w[0] for w in worst.values()):32.2e} {max(w[1] for w in worst.values()):32.2e}")

    # Records are listed by parameter set, variant, frequency: these are the first set's four variants.
    timed = list(range(0, FREQUENCIES * len(VARIANTS), FREQUENCIES))
    best = {"Pendulum loop": np.inf, "compiled": np.inf}
    for _ in range(args.rounds):
        for label, run in (("Pendulum loop", pendulum_loop), ("compiled", simulate_record)):
            clock = time.perf_counter()
            for i in timed:
                run(records[i][1], t, inputs[i])
            best[label] = min(best[label], (time.perf_counter() - clock) / (len(timed) * (t.size - 1)))
    print(f"per sample (Table 1's four variants, best of {args.rounds} rounds): Pendulum loop "
          f"{1e6 * best['Pendulum loop']:.2f} us, compiled {1e6 * best['compiled']:.3f} us, speed-up "
          f"{best['Pendulum loop'] / best['compiled']:.0f}x")


if __name__ == "__main__":
    main()
