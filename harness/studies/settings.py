"""How long and how finely each run of a study is simulated and read.

Standard library only, so that the command line can show these defaults
without importing the numerical stack.
"""

import dataclasses
import math

# THD is read from this many harmonics; a period needs more than twice as
# many samples to resolve them.
N_HARMONICS = 10
MIN_STEPS_PER_PERIOD = 2 * N_HARMONICS + 2
# Most communication steps of one run: its record (time, alpha, M_w, stuck)
# and the analysis's copies take some 100 bytes a step, 1 GB at this size,
# on every worker at once.
MAX_RUN_STEPS = 10_000_000
# Most runs of a sweep unless forced (--force): some hours on a workstation,
# and every run is defined in memory before the first starts.
MAX_RUNS = 100_000


def is_int(value):
    """Whether ``value`` is an int proper (not a bool, not an integral float)."""
    return isinstance(value, int) and not isinstance(value, bool)


def require(ok, key, allowed, value):
    """ValueError ``"<key> = <value> is not allowed: it must be <allowed>"`` unless ``ok``."""
    if not ok:
        raise ValueError(f"{key} = {value!r} is not allowed: it must be {allowed}")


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

    t_transient: float = 40.0
    periods: int = 20
    steps_per_period: int = 64
    max_period: int = 16
    seed: int = 0

    def __post_init__(self):
        require(math.isfinite(self.t_transient) and self.t_transient >= 0, "run.t_transient",
                 "a number of seconds >= 0", self.t_transient)
        require(is_int(self.periods) and self.periods >= 2, "run.periods", "an integer >= 2", self.periods)
        require(is_int(self.steps_per_period) and self.steps_per_period >= MIN_STEPS_PER_PERIOD,
                 "run.steps_per_period", f"an integer >= {MIN_STEPS_PER_PERIOD} (to resolve {N_HARMONICS} "
                 "harmonics)", self.steps_per_period)
        require(is_int(self.max_period) and self.max_period >= 1, "run.max_period", "an integer >= 1",
                 self.max_period)
        require(is_int(self.seed) and self.seed >= 0, "run.seed", "an integer >= 0", self.seed)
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
