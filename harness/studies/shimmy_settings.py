"""How each run of the shimmy study is simulated and read, and the study's default grid.

Standard library only, so that the command line can show these defaults
without importing the numerical stack.
"""

import dataclasses
import math

from .._validate import is_int, require

COUPLINGS = ("gauss-seidel", "jacobi")
# Speeds, m/s: 33 log-spaced from 5 mm/s to 60 m/s, through both linear critical speeds of Table 1's
# wheel on the default tyre (0.054 and 25.85 m/s).
DEFAULT_SPEEDS = tuple(round(0.005 * (60.0 / 0.005) ** (i / 32), 6) for i in range(33))
# Start angles, rad: a quarter, twice and eight times Table 1's freeplay alpha_0 = 0.01 rad.
DEFAULT_AMPLITUDES = (0.0025, 0.02, 0.08)
# Speeds whose runs (at the readings' start angle) are read in the phase plane, m/s.
DEFAULT_READINGS_SPEEDS = (0.02, 20.0)
# Longest run (s) and step of the study (s) a run may take; beyond, a run's record would not fit in memory.
MAX_RUN_STEPS = 10_000_000


@dataclasses.dataclass(frozen=True)
class ShimmySettings:
    """How long and how finely each shimmy run is simulated, and how it is read.

    Parameters
    ----------
    step : float
        Communication step, s. With Gauss-Seidel the coupling error of the
        growth rates is O(step^2): at 5e-4 s the linear critical speed moves
        by 0.1 %, at 1e-3 s by 0.4 % (Jacobi: 5 % and 10 %).
    coupling : {"gauss-seidel", "jacobi"}
        How the master moves the values between the FMUs (phaseplane.coupled.master).
    t_stop : float
        Longest run, s; a whole number of steps.
    alpha_limit : float
        Angle, rad, at which a run stops as growing without bound (the tyre is
        linear: nothing limits the amplitude once the friction and the
        freeplay are outgrown).
    decay_ratio : float
        A run stops as decayed when its half-cycle amplitude falls below this
        fraction of its start angle.
    settle_cycles, fit_cycles : int
        The growth rate of a run is the slope of the log amplitude over
        ``fit_cycles`` cycles after ``settle_cycles`` (the non-oscillating
        mode of the relaxation dies out meanwhile).
    end_cycles : int
        Cycles at the end of a run read for its amplitude, trend and frequency.
    steady_tolerance : float
        Relative change of amplitude per cycle below which the end of a run is
        steady (a limit cycle, or a neutral oscillation).
    readings_cycles : int
        Cycles at the end of a readings run analysed in the phase plane.
    readings_t_stop : float
        Longest readings run, s (a limit cycle must have settled to the
        reading's tolerance, 1e-5 of its amplitude).
    """

    step: float = 5e-4
    coupling: str = "gauss-seidel"
    t_stop: float = 30.0
    alpha_limit: float = 1.0
    decay_ratio: float = 1e-3
    settle_cycles: int = 2
    fit_cycles: int = 8
    end_cycles: int = 8
    steady_tolerance: float = 1e-3
    readings_cycles: int = 20
    readings_t_stop: float = 150.0

    def __post_init__(self):
        require(math.isfinite(self.step) and self.step > 0, "step", "a number of seconds > 0", self.step)
        require(self.coupling in COUPLINGS, "coupling", f"one of {', '.join(COUPLINGS)}", self.coupling)
        for name in ("t_stop", "readings_t_stop"):
            value = getattr(self, name)
            require(math.isfinite(value) and value > 0, name, "a number of seconds > 0", value)
            steps = round(value / self.step)
            require(steps >= 1 and abs(steps * self.step - value) <= 1e-9 * value, name,
                    f"a whole number of steps of {self.step!r} s", value)
            require(steps <= MAX_RUN_STEPS, f"{name} / step", f"at most {MAX_RUN_STEPS} steps (a run's record must "
                    "fit in memory)", steps)
        require(self.alpha_limit > 0, "alpha_limit", "an angle > 0 rad (inf: no limit)", self.alpha_limit)
        require(0 < self.decay_ratio < 1, "decay_ratio", "a fraction between 0 and 1", self.decay_ratio)
        for name in ("settle_cycles", "fit_cycles", "end_cycles", "readings_cycles"):
            value = getattr(self, name)
            require(is_int(value) and value >= (0 if name == "settle_cycles" else 2), name,
                    "an integer >= 0" if name == "settle_cycles" else "an integer >= 2", value)
        require(math.isfinite(self.steady_tolerance) and self.steady_tolerance > 0, "steady_tolerance",
                "a fraction > 0", self.steady_tolerance)

