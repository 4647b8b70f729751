"""Records of the paper's four variants, each diagnosed, and the README's figure of the diagnoses.

Table 1's system (M_TS0 = 0.25 N.m) as variant 1 (linear), 2 (freeplay only),
3 (dry friction only) and 4 (both), each forced from rest by M = sin(omega t)
N.m at omega = omega_0/2 = 7.07 rad/s, simulated by the package's FMU (built on
first use) through M_ext, in a child process, 8 s at Ts = 2 ms, alpha plus the paper's noise
(np = 5e-10 rad^2/Hz, seed = the variant). Writes ``variant<N>.csv`` (columns
t, M, alpha) into OUT, prints each diagnosis in a line and draws the
Lissajous figure of each record beside its four fitted models, one row per
variant, into FIGURE.

Run: ``python examples/diagnose_variants.py [OUT [FIGURE]]`` (default: the
current folder and ``diagnose.png``)
"""

import math
import sys
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.figure import Figure

import phaseplane as pp
from phaseplane.fmi.fresh_process import run_isolated
from phaseplane.noise import add_noise, sigma_from_power
from phaseplane.plotting.identify import diagnosis_row
from phaseplane.plotting.phase_plane import _RC

TABLE1 = {"J": 0.5, "mu": 0.5, "k": 100.0, "alpha_0": 0.01, "M_TK0": 0.2, "M_TS0": 0.25}
VARIANTS = {1: {"alpha_0": 0.0, "M_TK0": 0.0, "M_TS0": 0.0}, 2: {"M_TK0": 0.0, "M_TS0": 0.0}, 3: {"alpha_0": 0.0},
            4: {}}
STEP, DURATION, NOISE_POWER = 2e-3, 8.0, 5e-10
OMEGA = 0.5 * math.sqrt(TABLE1["k"] / TABLE1["J"])


def main(out=".", figure="diagnose.png"):
    t = STEP * np.arange(round(DURATION / STEP) + 1)
    M = np.sin(OMEGA * t)
    # The FMU runs in a fresh interpreter: the records are the FMU's own, whatever this one imported.
    runs = [{"parameters": {**TABLE1, **off, "M_w0": 0.0}, "t_stop": t[-1], "step_size": STEP,
             "M_ext": (t[:-1], M[:-1]), "outputs": ("alpha",)} for off in VARIANTS.values()]
    records = run_isolated(pp.default_fmu(), runs)
    with matplotlib.rc_context(_RC):
        fig = Figure(figsize=(15, 2.9 * len(VARIANTS)), layout="constrained")
        rows = fig.subplots(len(VARIANTS), 5)
        for row, variant, record in zip(rows, VARIANTS, records):
            alpha = add_noise(record["alpha"], sigma_from_power(NOISE_POWER, STEP), seed=variant)
            path = Path(out) / f"variant{variant}.csv"
            np.savetxt(path, np.column_stack([t, M, alpha]), delimiter=",", header="t,M,alpha", comments="",
                       fmt="%.17g")
            report = pp.diagnose(t, M, alpha, held=True)  # the FMU holds M_ext over each step
            print(f"{path}: freeplay {report['freeplay']}, dry friction {report['dry_friction']}, confidence "
                  f"{report['confidence']}, {report['wall_s']:.1f} s")
            diagnosis_row(row, t, M, alpha, report, label=f"variant {variant} ")
        fig.savefig(figure, dpi=60, metadata={"Software": None})
    print(f"wrote {figure}")


if __name__ == "__main__":
    main(*sys.argv[1:])
