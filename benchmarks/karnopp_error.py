"""Error of the paper's hard-zeroing scheme (solver 1, karnopp) against the
exact solver, for velocity windows e and internal steps h.

Variant 4 forced (Table 1), 20 s, alpha compared at every 1 ms point, with
M_TS0 = M_TK0 and with M_TS0 > M_TK0, through the package's FMU. Prints
max |alpha_karnopp - alpha_exact| in rad and the observed order in e
between successive windows.

    python benchmarks/karnopp_error.py [--t-end 20]
"""

import argparse
import math

import numpy as np

import phaseplane as pp

WINDOWS = (1e-3, 1e-4, 1e-5)
STEPS = (1e-4, 1e-5)
CASES = {"M_TS0 = M_TK0 = 0.2": {}, "M_TS0 = 0.3 > M_TK0 = 0.2": {"M_TS0": 0.3}}


def alpha_record(parameters, t_end, h=1e-3):
    """alpha (rad) at every communication point of a forced run of variant 4."""
    return pp.simulate(t_stop=t_end, step=h, outputs=("alpha",), **parameters)["alpha"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--t-end", type=float, default=20.0)
    args = parser.parse_args()
    print(f"{'case':<28} {'h_karnopp s':>11} " + " ".join(f"{'e=' + format(e, 'g'):>10}" for e in WINDOWS)
          + "  order in e")
    for label, case in CASES.items():
        exact = alpha_record(case, args.t_end)
        for h in STEPS:
            errors = []
            for e in WINDOWS:
                karnopp = alpha_record({**case, "solver": 1, "epsilon": e, "h_karnopp": h}, args.t_end)
                errors.append(float(np.max(np.abs(karnopp - exact))))
            orders = [math.log10(a / b) for a, b in zip(errors, errors[1:])]
            print(f"{label:<28} {h:>11g} " + " ".join(f"{x:10.2e}" for x in errors)
                  + "  " + ", ".join(f"{o:.2f}" for o in orders))


if __name__ == "__main__":
    main()
