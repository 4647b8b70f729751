"""How long and how finely each run of a study is simulated and read.

Standard library only (its checks are :mod:`phaseplane._validate`'s scalar
ones), so that the command line can show these defaults without importing
the numerical stack.
"""

import dataclasses
import math

from .. import defaults
from .._validate import count, is_int, nonnegative, require

# THD is read from N_HARMONICS harmonics; a period needs more than twice as
# many samples to resolve them.
N_HARMONICS = defaults.N_HARMONICS
MIN_STEPS_PER_PERIOD = 2 * N_HARMONICS + 2
# Most communication steps of one run: its record (time, alpha, M_w, stuck)
# and the analysis's copies take some 100 bytes a step, 1 GB at this size,
# on every worker at once.
MAX_RUN_STEPS = 10_000_000
# Most runs of a sweep unless forced (--force): some hours on a workstation,
# and every run is defined in memory before the first starts.
MAX_RUNS = 100_000


@dataclasses.dataclass(frozen=True)
class RunSettings:
    """How long and how finely each run is simulated and read.

    Parameters
    ----------
    t_transient : float
        Time left out as the transient, s; rounded up to whole forcing periods.
        The default 40 s lets Table 1's free motion (decay rate mu/(2J) =
        0.5 1/s) fall by e^-20.
    periods : int
        Steady forcing periods simulated and analysed after the transient.
    steps_per_period : int
        Communication steps per forcing period; the exact solver does not
        depend on it, and whole periods put the stroboscopic instants on samples.
    max_period : int
        Largest period the Poincaré-map reading tries.
    seed : int
        Seed of the measurement noise (combined with each run's key).
    """

    t_transient: float = defaults.T_TRANSIENT
    periods: int = defaults.PERIODS
    steps_per_period: int = defaults.STEPS_PER_PERIOD
    max_period: int = defaults.MAX_PERIOD
    seed: int = defaults.SEED

    def __post_init__(self):
        nonnegative(self.t_transient, "run.t_transient")
        count(self.periods, "run.periods", 2)
        require(is_int(self.steps_per_period) and self.steps_per_period >= MIN_STEPS_PER_PERIOD,
                "run.steps_per_period", f"an integer >= {MIN_STEPS_PER_PERIOD} (to resolve {N_HARMONICS} "
                "harmonics)", self.steps_per_period)
        count(self.max_period, "run.max_period")
        count(self.seed, "run.seed", 0)
        steps = self.periods * self.steps_per_period
        if steps > MAX_RUN_STEPS:
            raise ValueError(f"run.periods x run.steps_per_period = {self.periods} x {self.steps_per_period} = "
                             f"{steps} steps per run, more than the {MAX_RUN_STEPS} a run may take (its record "
                             "must fit in memory): lower them")

    def timing(self, omega):
        """(transient periods, forcing period T in s, step in s) for forcing at ``omega`` (rad/s).

        Raises
        ------
        ValueError
            If the run would take more than MAX_RUN_STEPS steps.
        """
        period = 2.0 * math.pi / omega
        # The slack keeps a transient of exactly n periods at n despite rounding.
        n_transient = math.ceil(self.t_transient / period - 1e-9)
        steps = (n_transient + self.periods) * self.steps_per_period
        if steps > MAX_RUN_STEPS:
            raise ValueError(f"run.t_transient = {self.t_transient!r} s is {n_transient} forcing periods at "
                             f"omega = {omega!r} rad/s: with {self.periods} periods of {self.steps_per_period} "
                             f"steps a run would take {steps:.3g} steps, more than the {MAX_RUN_STEPS} a run may "
                             "take (its record must fit in memory): shorten t_transient")
        return n_transient, period, period / self.steps_per_period
