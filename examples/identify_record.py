"""Write ``record.csv``: a synthetic measured record for ``phaseplane identify``.

Table 1's system with M_TS0 = 0.25 N.m (static friction distinct from the
kinetic 0.2 N.m), simulated by the package's FMU (built on first use)
driven through ``M_ext`` by
:func:`phaseplane.identification.design.design_input` (6 s, Ts = 2 ms), alpha plus the
paper's measurement noise (np = 5e-10 rad^2/Hz, seed 1). Columns: t (s),
M (N.m), alpha (rad).

Run: ``python examples/identify_record.py [PATH]``
"""

import sys

import numpy as np

import phaseplane as pp
from phaseplane.identification.design import design_input
from phaseplane.noise import add_noise, sigma_from_power

TABLE1 = {"J": 0.5, "mu": 0.5, "k": 100.0, "alpha_0": 0.01, "M_TK0": 0.2, "M_TS0": 0.25}
STEP, DURATION, NOISE_POWER = 2e-3, 6.0, 5e-10


def main(path="record.csv"):
    t, M = design_input(DURATION, STEP, seed=0)
    record = pp.simulate(t_stop=t[-1], step=STEP, M_ext=M[:-1], outputs=("alpha",), M_w0=0.0, **TABLE1)
    alpha = add_noise(record["alpha"], sigma_from_power(NOISE_POWER, STEP), seed=1)
    np.savetxt(path, np.column_stack([t, M, alpha]), delimiter=",", header="t,M,alpha", comments="",
               fmt="%.17g")
    print(f"wrote {path}: {t.size} samples")


if __name__ == "__main__":
    main(*sys.argv[1:])
