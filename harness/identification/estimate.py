"""Identification of J, mu, k, alpha_0, M_TK0, M_TS0 from a record of moment and angle.

The record is first checked and prepared (:func:`prepare_fit_record`): rows
that are not measurements (values not finite, outliers) are left out and
said, gaps in the time stamps found, the noise of the angle estimated
(:func:`phaseplane.analysis.noise_model.estimate_noise`: white, AR(1) or
quantised), and the moment between the samples modelled as the record
implies (:mod:`.input_model`: a continuous input sampled, the moment's own
noise averaged out by a fitted periodic model where the column is noisy;
each sample held over its step, the FMI rule, only with ``held=True``, for
records of FMU runs). The moment drives the model as its external moment
``M_ext`` (built-in generator off); the fit minimises the sum of squared
differences between the record's angle and the simulated one (output
error), whitened by the noise model (for AR(1) noise its innovations), so
that at the true parameters that sum over the noise variance, ``chi2``, is
about chi-square with N degrees of freedom, on long records and with
coloured noise alike. Where the input model knows the moment inside a gap
(a periodic one) the simulation runs on through it; otherwise the longest
stretch without a gap is fitted.

Every stage is bounded: least-squares evaluations, differential-evolution
generations, profile points, and the wall time (``time_limit``): when a
bound stops a fit before it converges, the report says so (``converged``
False, a warning) and gives the best point found. A candidate whose free
motion is faster than the record's Nyquist rate is refused unsimulated.

Stages
------
1. *Equation error* (no simulation): ``J*a'' + mu*a' + k*luz(a, alpha_0) +
   M_TK0*sgn(a') = M_w`` is linear in J, mu, k, M_TK0 for given alpha_0, so a
   scan over alpha_0 with linear least squares on the equation filtered by a
   modulating function gives a first guess (biased, but near); the start
   state is then fitted (least squares, the guess held) on the record's
   first quarter ``global_window``. Where freeplay or friction is free and
   no start is given, the guess made without them (the linear model's) is
   taken instead where it fits the record's beginning better.
2. *Local*: ``scipy.optimize.least_squares`` (trust region, bounds) of the
   output error, the initial state included, on the first ``2*global_window``
   seconds, then on doubling lengths up to the whole record, each fit
   starting from the last (those that only start another to a relative
   tolerance of 1e-3: they need the basin, not the last digits); delta (below) held, since with a held input the
   output error is a staircase in it (a breakaway can only happen at a
   sample step). The Jacobian is by finite differences, with two rank-one
   (Broyden) updates from the steps between two of them, and a fresh one
   at the optimum for the covariance. Then a 1-D search of delta on the
   whole record and a fit of the others there.
3. *Global*, only where a fit from the guess is not at the noise level
   (its chi2 beyond five standard deviations of N): differential evolution
   (``scipy.optimize.differential_evolution``, seeded) of the output error on
   the first ``global_window`` seconds, in a box around the guess, and the
   fits of stage 2 from its point too, the better kept.
4. *Profile* of delta: the others refitted at delta values stepping out from
   the optimum until the 95 % likelihood-ratio region is left; the estimate
   is the profile's best point.

The simulator is :func:`phaseplane.identification.simulator.simulate_input`:
the FMU's own exact (event-located) solver, compiled with numba: no velocity
window, so finite differences of the output are clean.

Parametrisation: ``M_TS0 = M_TK0 + delta`` with ``delta >= 0`` (the model
treats any ``M_TS0 < M_TK0`` as ``M_TK0``), all parameters ``>= 0`` and
``J > 0``, by the bounds of the local stage.

Uncertainty: at each profile point inside the region, the covariance
``s^2 (G^T G)^-1`` from the Jacobian ``G`` of the simulated angle and the
residual variance ``s^2`` (linearisation, delta held; Student t quantile at
the optimum), the intervals of all points united (see :func:`_intervals`).
Linearising across delta instead gave intervals of mu and M_TS0 three times
too narrow: mu and M_TK0 follow a valley as delta moves. A parameter whose
influence on the angle is negligible is reported with no interval
(``None``).
"""

import contextlib
import hashlib
import math
import sys
import time
from dataclasses import dataclass, field

import numpy as np
from scipy import optimize, signal, stats

from ..analysis.artefacts import prepare_record, spans_gap
from ..analysis.noise_model import NoiseModel
from ..model.luz_tar import luz
from ..model.model import StepError
from ..process_pool import ProcessPool
from .compiled import solver
from .input_model import InputModel, dominant_frequency_share, input_model
from .simulator import PARAMETER_NAMES, simulate_input

__all__ = ["FitOptions", "FitRecord", "dominant_frequency_share", "fitted_angle", "identify", "identify_record",
           "prepare_fit_record", "warm_solver"]

STATE_NAMES = ("alpha_start", "alpha_dot_start")
# The optimizer's variables: M_TS0 is replaced by delta = M_TS0 - M_TK0 >= 0.
_VARIABLES = ("J", "mu", "k", "alpha_0", "M_TK0", "delta", "alpha_start", "alpha_dot_start")

# A parameter whose 100 % change moves the simulated angle by less than this
# fraction of the noise level (rms over the record) has no influence.
NO_INFLUENCE = 1e-3
CORRELATION_LIMIT = 0.99
# Seconds before a progress bar appears: short runs show none.
PROGRESS_DELAY = 1.0
# Samples a record needs (after its damaged rows are left out).
MIN_SAMPLES = 20
# Wall time (s) a fit may take by default: a stage still running then stops with its best point.
TIME_LIMIT = 600.0
# Relative finite-difference step of the Jacobian. With a held input a breakaway
# (|M_net| > M_TS0) or a stick happens at a step boundary: the angle is a
# staircase in M_TS0 (and has small jumps in the others). A step of 1 % spans
# many stairs and gives the mean slope; a tiny one sees a zero or an infinite
# derivative. A continuous input has no stairs, and 1 % is still far above rounding.
_FD_STEP = 1e-2
# Relative tolerance of a least squares whose optimum only starts another (_growing_fits).
_START_TOLERANCE = 1e-3
# Jacobians of the local stage between two by finite differences: rank-one updates from the steps
# (Broyden's), each saving a simulation per free variable.
_BROYDEN_UPDATES = 2
# Windows (s) of the equation-error guess: the smoothing that gives sgn(a')
# and luz(a), and the modulating function that averages the noise.
_DETECT_WINDOW = 0.15
_J_RANGE = 30.0
_MODULATING_WINDOW = 0.3


# --- the record ------------------------------------------------------------------

@dataclass(frozen=True)
class FitRecord:
    """A record prepared for fitting (:func:`prepare_fit_record`): what every fit of it shares.

    Attributes
    ----------
    t, M, alpha : numpy.ndarray
        The samples fitted: s, N.m (as measured), rad.
    input : InputModel
        The moment between the samples.
    noise : NoiseModel
        The noise of the angle: the residuals are whitened by it.
    gaps : tuple of phaseplane.analysis.artefacts.Gap
        Rows missing in the part fitted (the simulation runs through them).
    warnings : tuple of str
        What the preparation left out or restricted, in words.
    """

    t: np.ndarray = field(repr=False)
    M: np.ndarray = field(repr=False)
    alpha: np.ndarray = field(repr=False)
    input: InputModel
    noise: NoiseModel
    gaps: tuple = ()
    warnings: tuple = ()

    def head(self, samples):
        """The record of the first ``samples`` samples."""
        end = self.t[samples - 1]
        return FitRecord(self.t[:samples], self.M[:samples], self.alpha[:samples], self.input.head(samples),
                         self.noise, tuple(g for g in self.gaps if g.start < end), self.warnings)

    def describe(self):
        """JSON-able: ``samples``, ``span_s``, ``gaps`` (start, length, s), ``noise`` and ``input``."""
        return {"samples": int(self.t.size), "span_s": float(self.t[-1] - self.t[0]),
                "gaps": [g.as_dict() for g in self.gaps], "noise": self.noise.as_dict(),
                "input": self.input.describe()}


def prepare_fit_record(t, M, alpha, held=False):
    """A record of moment and angle checked and prepared for fitting (see :func:`_prepare`; the last few kept:
    a caller that fits one record many times, as diagnose does, prepares it once)."""
    arrays = [np.ascontiguousarray(x, dtype=float) for x in (t, M, alpha)]
    if len({x.shape for x in arrays}) > 1:
        return _prepare(*arrays, held)
    key = (bool(held), hashlib.blake2b(b"".join(x.tobytes() for x in arrays), digest_size=16).digest())
    if key not in _RECORDS:
        if len(_RECORDS) >= _MODELS_KEPT:
            _RECORDS.pop(next(iter(_RECORDS)))
        _RECORDS[key] = _prepare(*arrays, held)
    return _RECORDS[key]


_RECORDS = {}


def _prepare(t, M, alpha, held):
    """A record of moment and angle checked and prepared for fitting.

    :func:`phaseplane.analysis.artefacts.prepare_record` refuses what cannot
    be read (one line), leaves out values that are not finite and outliers,
    finds the gaps and the noise; the input model (:func:`.input_model.input_model`)
    then says what the moment does between the samples. Where it cannot say
    it inside a gap, the fit keeps the longest stretch without one.

    Parameters
    ----------
    t, M, alpha : array_like
        Sample times (s), moment M_w (N.m), angle (rad).
    held : bool
        The moment was held over each sample step (a record of an FMU run), not sampled from a continuous one.

    Returns
    -------
    FitRecord

    Raises
    ------
    ValueError
        In one line, for a record that cannot be fitted (see ``prepare_record``).
    """
    # (a constant angle is refused by identify_record: diagnose reads it as a wheel that does not move)
    measured = prepare_record(t, {"M_w": M, "alpha": alpha}, min_samples=MIN_SAMPLES,
                              may_be_constant=("M_w", "alpha"))
    t, M, alpha = measured.t, measured.columns["M_w"], measured.columns["alpha"]
    warnings, gaps = list(measured.warnings), measured.gaps
    model = input_model(t, M, held=held, gaps=gaps, noise=measured.noise["M_w"])
    if gaps and not model.spans_gaps:
        first, last = longest_stretch(t, gaps)
        if last - first < MIN_SAMPLES:
            raise ValueError(f"the longest stretch of the record without a gap has {last - first} samples; a fit "
                             f"needs at least {MIN_SAMPLES}")
        warnings.append(f"the moment is not periodic, so not known inside the gaps: only the longest stretch "
                        f"without one, t = {t[first]:.6g} to {t[last - 1]:.6g} s, is fitted")
        t, M, alpha, gaps = t[first:last], M[first:last], alpha[first:last], ()
        model = input_model(t, M, held=held, noise=measured.noise["M_w"])
    return FitRecord(t, M, alpha, model, measured.noise["alpha"], tuple(gaps), tuple(warnings))


def longest_stretch(t, gaps):
    """(first, end): the sample indices of the longest stretch of ``t`` (s) without one of the ``gaps``."""
    edges = [0] + [int(np.searchsorted(t, g.start, side="right")) for g in gaps] + [t.size]
    return max(zip(edges[:-1], edges[1:]), key=lambda pair: pair[1] - pair[0])


# --- stage 1: equation error -----------------------------------------------------

def equation_error_guess(record, fixed):
    """First guess of every free variable, without simulating.

    The equation of motion ``J*a'' + mu*a' + k*luz(a, alpha_0) +
    M_TK0*sgn(a') = M_w`` is filtered with one modulating function (see
    :func:`_modulating_kernels`): exact for the linear terms, the noise
    averaged away, no derivative of the record taken. For each alpha_0 of a
    scan up to max|a| it is then linear least squares in J, mu, k, M_TK0; the
    best alpha_0 is kept. sgn(a') and luz(a) come from a cubic Savitzky-Golay
    smoothing over 0.15 s, or a quarter of the angle's strongest period where
    that is shorter; the modulating function spans 0.3 s, or one such period
    where that is shorter (:func:`_strongest_period`), and at most half the
    longest stretch between gaps. The stuck intervals are not masked out:
    telling them from slow slipping needs a velocity threshold, and on noisy
    records every threshold tried misclassified half the samples and ruined
    J, while unmasked sticking only errs by the friction moment (at most
    M_TS0) where a' = a'' = 0. delta comes from the median of what is left
    for friction, ``|M_w - J a'' - mu a' - k*luz(a, alpha_0)|``, where |a'|
    is within three noise deviations of 0 (at rest and at reversals).
    Values are clipped to the physical domain. The windows that hold a gap
    are left out.

    Parameters
    ----------
    record : FitRecord
    fixed : dict
        Fixed values by name (parameters or initial state).

    Returns
    -------
    dict
        A value for every name of ``_VARIABLES``.
    """
    t, M, alpha = record.t, record.input.moment, record.alpha
    dt = float(np.median(np.diff(t)))
    period = _strongest_period(t, alpha)
    detect = _smoother(min(_DETECT_WINDOW, 0.25 * period) / dt, alpha.size)
    a, v, acceleration = (signal.savgol_filter(alpha, *detect, deriv=d, delta=dt) for d in range(3))
    v_noise = record.noise.sigma * np.linalg.norm(signal.savgol_coeffs(*detect, deriv=1, delta=dt))
    first, end = longest_stretch(t, record.gaps)  # a window fits between the gaps
    window = min(_MODULATING_WINDOW, period, 0.5 * (t[end - 1] - t[first]))
    kernels = _modulating_kernels(window / dt, dt)

    # Only the windows without a gap: one across a gap joins two stretches as if they were one (all of them
    # where gaps leave too few: a blurred guess is still a start).
    span = kernels[0].size - 1
    whole = ~spans_gap(record.gaps, t[:-span], t[span:])
    if np.count_nonzero(whole) < MIN_SAMPLES:
        whole[:] = True

    def smooth(x, kernel=0):
        return np.convolve(x, kernels[kernel], mode="valid")[whole]

    a_dot, a_ddot, moment, friction = smooth(alpha, 1), smooth(alpha, 2), smooth(M), smooth(np.sign(v))
    scan = [fixed["alpha_0"]] if "alpha_0" in fixed else np.linspace(0.0, float(np.max(np.abs(a))), 41)
    best = None
    for alpha_0 in scan:
        columns = {"J": a_ddot, "mu": a_dot, "k": smooth(luz(a, alpha_0)), "M_TK0": friction}
        values, cost = _linear_fit(columns, moment, fixed)
        if best is None or cost < best[1]:
            best = ({**values, "alpha_0": float(alpha_0)}, cost)
    guess = best[0]
    for name in ("mu", "k", "M_TK0"):
        guess[name] = max(guess[name], 0.0)
    # No natural frequency (nor decay rate mu/J) above a tenth of the Nyquist one: the record cannot show it, and the
    # exact solver's cost grows with it (a single-frequency record leaves J free to go to 0).
    guess["J"] = max(guess["J"], guess["k"] * (10.0 * dt / math.pi) ** 2, guess["mu"] * 10.0 * dt / math.pi, 1e-12)
    stuck = np.abs(v) <= 3.0 * v_noise
    # the friction's share of the moment where the wheel is at rest or turns back (inertia and damping taken
    # out: at a reversal J a'' is largest, and counted in, it made M_TS0 up to 50 times too large)
    net = np.abs(M - guess["J"] * acceleration - guess["mu"] * v - guess["k"] * luz(a, guess["alpha_0"]))[stuck]
    held = float(np.percentile(net, 50)) if net.size else 0.0
    guess["delta"] = max(held - guess["M_TK0"], 0.1 * guess["M_TK0"])
    guess.update(alpha_start=float(a[0]), alpha_dot_start=float(v[0]))
    guess.update(_variables_of(fixed))
    return guess


def _strongest_period(t, alpha):
    """The period (s) of the angle's strongest line (inf if it has none).

    Both windows of the guess must pass the motion: a cubic filter over
    0.15 s flattened a 10 Hz swing (the guess gave k = 0), and a modulating
    function over 0.3 s, two periods of an 8 Hz swing, left the equation
    little of the motion but its drift (J came out 150 times too small).
    """
    line = dominant_frequency_share(t, alpha)[1]
    return 2.0 * math.pi / line if line > 0.0 else math.inf


def _smoother(samples, size):
    """(window, order) of a cubic Savitzky-Golay filter about ``samples`` long, odd, at most ``size``."""
    window = min(max(7, 2 * round(samples / 2) + 1), size - (1 - size % 2))
    return window, min(3, window - 1)


def _modulating_kernels(samples, dt):
    """phi, phi', phi'' (times dt) of phi(tau) = sin^4(pi*tau/T), T about ``samples`` steps.

    phi and its first two derivatives vanish at both ends, so filtering an
    equation with phi turns a' into the convolution with phi' and a'' into
    that with phi'' (integration by parts, no boundary terms): no
    derivative of the noisy record is ever taken.
    """
    n = max(int(samples), 8)
    w = math.pi / (n * dt)
    x = w * dt * np.arange(n + 1)
    sin, cos = np.sin(x), np.cos(x)
    phi = sin ** 4
    phi_1 = 4.0 * w * sin ** 3 * cos
    phi_2 = 4.0 * w * w * (3.0 * sin ** 2 * cos ** 2 - sin ** 4)
    return [k * dt for k in (phi, phi_1, phi_2)]


def _linear_fit(columns, rhs, fixed):
    """Least squares of ``sum(value*column) = rhs``, fixed values moved to the right.

    Returns the values and the sum of squared equation errors.
    """
    rhs = rhs.copy()
    free = []
    for name, column in columns.items():
        if name in fixed:
            rhs -= fixed[name] * column
        else:
            free.append(name)
    values = {name: fixed[name] for name in columns if name in fixed}
    if free:
        A = np.column_stack([columns[name] for name in free])
        solution = np.linalg.lstsq(A, rhs, rcond=None)[0]
        values.update(zip(free, solution.tolist()))
        rhs = rhs - A @ solution
    return values, float(rhs @ rhs)


def _variables_of(params):
    """Optimizer variables (delta instead of M_TS0) from parameter values, where defined."""
    out = {name: value for name, value in params.items() if name != "M_TS0"}
    if "M_TS0" in params and "M_TK0" in params:
        out["delta"] = params["M_TS0"] - params["M_TK0"]
    return out


def _scales(guess, M, alpha):
    """A typical magnitude of each variable: the guess, or a floor where it may be ~0.

    Used for the finite-difference steps, the global box and the influence test.
    """
    a_max, m_max = float(np.max(np.abs(alpha))), float(np.max(np.abs(M)))
    J, k = abs(guess["J"]), abs(guess["k"])
    floors = {"J": J, "k": max(k, 0.01 * m_max / max(a_max, 1e-12)), "mu": 0.05 * math.sqrt(J * k),
              "alpha_0": 0.1 * a_max, "M_TK0": 0.05 * m_max, "delta": 0.05 * m_max, "alpha_start": 0.1 * a_max,
              "alpha_dot_start": 0.1 * a_max * math.sqrt(k / J)}
    return {name: max(abs(guess[name]), floor, 1e-12) for name, floor in floors.items()}


# --- the output-error problem ----------------------------------------------------

class _Problem:
    """Simulated angle and whitened output error as functions of the free variables.

    Parameters
    ----------
    record : FitRecord
        The record (or the part of it being fitted).
    base : dict
        A value for every name of ``_VARIABLES``: used for those not free.
    free : sequence of str
        The variables of the vector ``x``, in order.
    M_TS0 : float or None
        A fixed M_TS0 (N.m); None when it is ``M_TK0 + delta``.
    """

    def __init__(self, record, base, free, M_TS0=None):
        self.record = record
        self.base, self.free, self.M_TS0 = dict(base), tuple(free), M_TS0
        self.fastest = math.pi / float(np.median(np.diff(record.t)))  # the Nyquist rate, rad/s

    def with_base(self, base):
        """The same problem from other values of the variables not free."""
        return _Problem(self.record, base, self.free, self.M_TS0)

    def values(self, x):
        """All variables, ``x`` placed in the free ones."""
        return {**self.base, **dict(zip(self.free, np.asarray(x, dtype=float).tolist()))}

    def parameters(self, x):
        """The six model parameters (N.m for the moments) at ``x``."""
        v = self.values(x)
        params = {name: v[name] for name in PARAMETER_NAMES[:5]}
        params["M_TS0"] = self.M_TS0 if self.M_TS0 is not None else v["M_TK0"] + v["delta"]
        return params

    def angle(self, x):
        """Simulated alpha (rad) at the record's samples.

        A candidate whose free motion is faster than the record's Nyquist
        rate (sqrt(k/J) or mu/J) is refused unsimulated (StepError): the
        record cannot show such a motion, and the exact solver's cost grows
        with its rate (an absurd J of 1e-11 took minutes a simulation).
        """
        p, v = self.parameters(x), self.values(x)
        if not p["J"] > 0.0 or max(math.sqrt(p["k"] / p["J"]), p["mu"] / p["J"]) > self.fastest:
            raise StepError(f"the free motion of J = {p['J']:.3g} kg.m2, mu = {p['mu']:.3g} N.m.s/rad, "
                            f"k = {p['k']:.3g} N.m/rad is faster than the record's Nyquist rate")
        return simulate_input(p, self.record.input, v["alpha_start"], v["alpha_dot_start"])

    def residual(self, x):
        """The output error whitened by the angle's noise model (rad); None where the model cannot be stepped
        (or is refused: :meth:`angle`)."""
        try:
            error = self.angle(x) - self.record.alpha
        except StepError:  # Zeno-like chatter of an absurd candidate, or a motion the record cannot show
            return None
        return self.record.noise.whiten(error, self.record.t)

    def cost(self, x):
        """Sum of squared whitened output errors, rad^2 (huge where the model cannot be stepped)."""
        r = self.residual(x)
        return 1e100 if r is None else float(r @ r)


def _cost(problem, x):
    return problem.cost(x)


def _residual(problem, x):
    return problem.residual(x)


class _OutOfTime(Exception):
    """The fit's wall time is over (caught by each stage, which then gives its best point)."""


class _Runs:
    """Where the simulations run (``workers`` processes, or here), the bar that counts them, the wall-time bound.

    Parameters
    ----------
    workers : int
        Processes; <= 1 runs everything in this one.
    bar : tqdm.tqdm
        The progress bar (disabled when no progress is wanted).
    deadline : float
        ``time.perf_counter()`` after which no new batch of simulations starts.
    """

    def __init__(self, workers, bar, deadline):
        self.workers, self.bar, self.deadline = workers, bar, deadline
        self._pool, self._grace = None, False
        self.out_of_time = False

    def stage(self, name):
        """Name the stage on the bar."""
        self.bar.set_description_str(f"identify: {name}")

    @contextlib.contextmanager
    def on(self, problem):
        """Run the simulations of ``problem`` (:meth:`costs`, :meth:`residuals`) until the block ends."""
        with ProcessPool(self.workers if self.workers > 1 else 0, payload=problem) as pool:
            previous, self._pool = self._pool, pool
            try:
                yield self
            finally:
                self._pool = previous

    @contextlib.contextmanager
    def grace(self):
        """Simulations allowed past the deadline (the few a stage needs to report its best point)."""
        self._grace = True
        try:
            yield
        finally:
            self._grace = False

    def _map(self, function, points):
        if not self._grace and time.perf_counter() > self.deadline:
            self.out_of_time = True
            raise _OutOfTime
        out = self._pool.map(function, list(points))
        self.bar.update(len(out))
        return out

    def costs(self, points):
        """The problem's cost at each point, as a list."""
        return self._map(_cost, points)

    def residuals(self, points):
        """The problem's whitened residual (or None) at each point, as a list."""
        return self._map(_residual, points)


# --- stage 2: global -------------------------------------------------------------

def _global_stage(problem, scales, iterations, popsize, seed, runs):
    """Differential evolution of the window's output error; returns (best x, evaluations)."""
    x0 = np.array([problem.base[name] for name in problem.free])
    box = [(x / 3.0, 3.0 * x) if name in ("J", "k") else (0.0, 3.0 * scales[name])
           for name, x in zip(problem.free, x0)]
    x0 = np.clip(x0, [lo for lo, _ in box], [hi for _, hi in box])
    best = {"x": x0, "cost": math.inf, "evaluations": 0}

    def evaluate(_, points):
        points = list(points)
        costs = runs.costs(points)
        best["evaluations"] += len(points)
        i = int(np.argmin(costs))
        if costs[i] < best["cost"]:
            best.update(x=np.array(points[i]), cost=costs[i])
        return costs

    with runs.on(problem):
        try:
            # Each generation is evaluated by evaluate (the function scipy hands over is problem.cost).
            result = optimize.differential_evolution(
                problem.cost, box, maxiter=iterations, popsize=popsize, tol=1e-6, polish=False,
                init="latinhypercube", x0=x0, seed=np.random.default_rng(seed), updating="deferred",
                workers=evaluate)
        except _OutOfTime:
            return best["x"], best["evaluations"]
    return result.x, int(result.nfev)


# --- stage 3: local --------------------------------------------------------------

def _local_stage(problem, scales, max_evaluations, runs, tolerance=1e-10):
    """Bounded least squares of the record's whitened output error (``tolerance``: scipy's ftol, xtol, gtol).

    Returns scipy's result, with ``converged`` (a status of 1 to 4) and
    ``timed_out``: stopped by the wall-time bound at the best point found
    (``status`` 0, as for the evaluation bound).
    """
    free = problem.free
    x0 = np.array([problem.base[name] for name in free])
    # J within a factor _J_RANGE of the guess: where the record does not pin J down (one forcing
    # frequency), J -> 0 would raise the natural rate, and the solver's cost, without bound.
    lower = np.array([scales["J"] / _J_RANGE if name == "J" else -np.inf if name in STATE_NAMES else 0.0
                      for name in free])
    upper = np.array([scales["J"] * _J_RANGE if name == "J" else np.inf for name in free])
    x0 = np.maximum(x0, lower + 1e-9 * np.array([scales[name] for name in free]))
    typical = np.array([scales[name] for name in free])
    failed = None  # the residual given where the model cannot be stepped: far worse than any
    last, best = {}, {"cost": math.inf, "evaluations": 0}

    def residual(x):
        nonlocal failed
        r = runs.residuals([x])[0]
        best["evaluations"] += 1
        if r is None:
            if failed is None:
                failed = np.full(problem.record.alpha.size, 1e3 * max(float(np.ptp(problem.record.alpha)), 1e-12))
            r = failed
        last["x"], last["r"] = x.copy(), r
        cost = float(r @ r)
        if cost < best["cost"]:
            best.update(x=x.copy(), r=r, cost=cost)
        return r

    def differences(x, f0):
        steps = _FD_STEP * np.maximum(np.abs(x), typical)
        points = [x + h * e for h, e in zip(steps, np.eye(x.size))]
        columns = [np.zeros_like(f0) if r is None else (r - f0) / h for r, h in zip(runs.residuals(points), steps)]
        return np.column_stack(columns)

    def jacobian(x):
        """Finite differences, then _BROYDEN_UPDATES rank-one (Broyden) updates from the steps taken, in turn."""
        f0 = last["r"] if np.array_equal(last.get("x"), x) else residual(x)
        given = best.get("given")  # (x, residual, Jacobian, updates since the last finite differences)
        if given is not None and given[3] < _BROYDEN_UPDATES:
            dx = x - given[0]
            norm = float(dx @ dx)
            if norm > 0.0:
                J = given[2] + np.outer(f0 - given[1] - given[2] @ dx, dx / norm)
                best["given"] = (x.copy(), f0, J, given[3] + 1)
                return J
        J = differences(x, f0)
        best["given"] = (x.copy(), f0, J, 0)
        return J

    with runs.on(problem):
        try:
            fit = optimize.least_squares(residual, x0, jac=jacobian, bounds=(lower, upper), method="trf",
                                         x_scale="jac", ftol=tolerance, xtol=tolerance, gtol=tolerance,
                                         max_nfev=max_evaluations)
        except _OutOfTime:
            with runs.grace():  # the best point and its Jacobian (at the start, if nothing ran before)
                x = best["x"] if "x" in best else x0
                jac = differences(x, best["r"] if "x" in best else residual(x))
            fit = optimize.OptimizeResult(x=best["x"], fun=best["r"], jac=jac, nfev=best["evaluations"],
                                          njev=1, status=0, message="stopped at the wall-time bound")
            fit.converged, fit.timed_out = False, True
            return fit
    # (a fit whose every point the model refused, the failed residual throughout, has converged to nothing)
    fit.converged = bool(fit.status > 0) and (failed is None or best["cost"] < float(failed @ failed))
    fit.timed_out = False
    given = best.get("given")
    if given is None or given[3] > 0 or not np.array_equal(given[0], fit.x):  # the covariance needs a fresh one
        with runs.on(problem), runs.grace():
            fit.jac = differences(fit.x, fit.fun)
    return fit


# --- uncertainty -----------------------------------------------------------------

def _uncertainty(problem, x, G, residual, scales):
    """Covariance of the estimates from the Jacobian ``G`` (rad per unit of x) and the residual.

    Returns
    -------
    names : list of str
        The estimated quantities (parameters, then initial state).
    cov : numpy.ndarray
        Their covariance; rows of quantities without influence are NaN.
    influential : numpy.ndarray of bool
        Whether each quantity changes the simulated angle measurably.
    s : float
        Residual standard deviation (rad), ``sqrt(SSR / (N - p))``.
    """
    n, p = G.shape
    s = math.sqrt(float(residual @ residual) / max(n - p, 1))
    magnitude = np.maximum(np.abs(x), [scales[name] for name in problem.free])
    influence = np.linalg.norm(G, axis=0) * magnitude / math.sqrt(n)
    active = influence > NO_INFLUENCE * max(s, 1e-15)
    cov_x = np.zeros((p, p))
    if np.any(active):
        norms = np.linalg.norm(G[:, active], axis=0)
        scaled = G[:, active] / norms
        cov_x[np.ix_(active, active)] = s * s * np.linalg.pinv(scaled.T @ scaled) / np.outer(norms, norms)
    names = [name for name in (*PARAMETER_NAMES, *STATE_NAMES) if name in problem.free]  # report order
    order = [problem.free.index(name) for name in names]
    influential = active[order]
    cov = cov_x[np.ix_(order, order)]
    cov[~influential, :] = cov[:, ~influential] = np.nan
    return names, cov, influential, s


def _scan_delta(problem, scale, runs):
    """Best delta = M_TS0 - M_TK0 (N.m) by a 1-D search, the other variables held; and the runs it took.

    With the input held over each sample step, a breakaway can only happen
    at a step boundary: the output error is a staircase in delta, whose
    finite-difference slope is 0 or huge, so least squares cannot move it
    (with a continuous input it is smooth but still ragged where a stick
    phase appears or vanishes). The search evaluates a grid over ``[0,
    max(3*scale, 2*delta)]``, then a finer one between the best point's
    neighbours, and returns the middle of the lowest plateau.
    """
    with runs.on(problem):
        def costs(grid):
            return np.array(runs.costs([np.array([d]) for d in grid]))

        grid = np.linspace(0.0, max(3.0 * scale, 2.0 * problem.base["delta"]), 25)
        best = int(np.argmin(costs(grid)))
        fine = np.linspace(grid[max(best - 1, 0)], grid[min(best + 1, grid.size - 1)], 17)
        cost = costs(fine)
    plateau = np.flatnonzero(cost == cost.min())
    return float(0.5 * (fine[plateau[0]] + fine[plateau[-1]])), grid.size + fine.size


# Steps out from the optimum of the delta profile, in units of 0.15 scale: fine near it, then growing.
_PROFILE_OFFSETS = (1, 2, 3, 4, 6, 8, 12, 16, 24)
# A profile point needs its sum of squares to about 0.1 sigma^2 in 1e4 sigma^2, not the last digit.
_PROFILE_EVALUATIONS, _PROFILE_TOLERANCE = 15, 1e-6


def _ssr(fit):
    return float(fit.fun @ fit.fun)


def _limit(ssr, samples, parameters):
    """Sum of squares bounding the 95 % likelihood-ratio region of one parameter: ssr*(1 + F(1, N-p)/(N-p))."""
    dof = max(samples - parameters, 1)
    return ssr * (1.0 + float(stats.f.ppf(0.95, 1, dof)) / dof)


def _profile_delta(problem, fit, scales, runs):
    """Profile of the output error over delta = M_TS0 - M_TK0: the other variables refitted at each delta.

    From the optimum ``(problem, fit)`` (delta held in ``problem.base``)
    steps out on both sides, each fit starting from its neighbour's, until
    the sum of squares leaves the 95 % region or delta reaches 0. The valley
    the others follow as delta moves (mu and M_TK0 make up for a changed
    breakaway) is what a linearisation across the staircase misses.

    Returns
    -------
    list of (problem, fit)
        Sorted by delta, the optimum included.
    """
    limit = _limit(_ssr(fit), problem.record.alpha.size, fit.x.size + 1)
    centre, step = problem.base["delta"], 0.15 * scales["delta"]
    points = [(problem, fit)]
    for direction in (-1.0, 1.0):
        previous = (problem, fit)
        for offset in _PROFILE_OFFSETS:
            delta = max(centre + direction * step * offset, 0.0)
            start = {**previous[0].values(previous[1].x), "delta": delta}
            here = problem.with_base(start)
            previous = (here, _unchanged(here, previous[1], runs)
                        or _local_stage(here, scales, _PROFILE_EVALUATIONS, runs, _PROFILE_TOLERANCE))
            points.append(previous)
            if _ssr(previous[1]) > limit or delta == 0.0 or runs.out_of_time:
                break
        if runs.out_of_time:
            break
    return sorted(points, key=lambda point: point[0].base["delta"])


def _unchanged(problem, fit, runs):
    """``fit`` (of the neighbouring profile point) where ``problem``'s delta leaves its motion as it is, else None.

    M_TS0 acts only through the stick condition at a stop (|M_net| <= M_S):
    where no stop of the fitted motion changes its outcome, the motion at
    the new delta is the same to the last bit, and the neighbour's optimum
    (with its Jacobian) is taken for this point's: one simulation tells,
    instead of a least squares (on a record whose wheel never sticks, every
    point of the profile).
    """
    residual = problem.residual(fit.x)  # here: one simulation needs no pool of workers
    runs.bar.update(1)
    return fit if residual is not None and np.array_equal(residual, fit.fun) else None


def _intervals(points, limit, s, scales, influential):
    """95 % intervals by name: None for a quantity without influence (or unbounded M_TS0).

    Each point of the profile whose sum of squares S is below ``limit``
    contributes its linearised interval, estimate +- sqrt((limit - S)/s^2)
    standard errors (t_0.975 of them at the optimum), and the intervals are
    united. M_TS0 = M_TK0 + delta gets M_TK0's standard error at each point,
    and its ends are carried to where S crosses ``limit`` between the last
    point inside and the first outside (linear in S).
    """
    ci = {}
    for problem, fit in points:
        ssr = _ssr(fit)
        if ssr > limit:
            continue
        names, cov, _, _ = _uncertainty(problem, fit.x, fit.jac, fit.fun, scales)
        values = {**problem.parameters(fit.x), **problem.values(fit.x)}
        with np.errstate(invalid="ignore"):  # a variance below 0 by rounding: no interval (NaN, left out)
            errors = dict(zip(names, np.sqrt(np.diag(cov)).tolist()))
        if len(points) > 1:
            errors["M_TS0"] = errors["M_TK0"] if "M_TK0" in influential else 0.0
        width = math.sqrt((limit - ssr) / (s * s))
        for name, error in errors.items():
            if math.isfinite(error) and (name in influential or name == "M_TS0"):
                low, high = ci.get(name, (math.inf, -math.inf))
                ci[name] = [min(low, values[name] - width * error), max(high, values[name] + width * error)]
    if len(points) > 1:
        ci["M_TS0"] = _profile_ends(points, limit, ci["M_TS0"])
    return ci


def _profile_ends(points, limit, interval):
    """``interval`` of M_TS0 (N.m) widened to where the profile crosses ``limit``; None if it never does above."""
    ssr = [_ssr(fit) for _, fit in points]
    M_TS0 = [problem.parameters(fit.x)["M_TS0"] for problem, fit in points]
    inside = [i for i, value in enumerate(ssr) if value <= limit]
    first, last = inside[0], inside[-1]
    if last == len(points) - 1:  # the walk up never left the region
        return None

    def crossing(i, j):  # i inside, j outside
        return M_TS0[i] + (limit - ssr[i]) / (ssr[j] - ssr[i]) * (M_TS0[j] - M_TS0[i])

    low = crossing(first, first - 1) if first > 0 else points[0][0].parameters(points[0][1].x)["M_TK0"]
    return [min(interval[0], low), max(interval[1], crossing(last, last + 1))]


def _lag1(r):
    """Lag-1 autocorrelation of the residual (about 0 +- 1/sqrt(N) if white)."""
    r = r - r.mean()
    denominator = float(r @ r)
    return float(r[1:] @ r[:-1]) / denominator if denominator > 0.0 else 0.0


# --- warnings --------------------------------------------------------------------

def _warnings(names, values, ci, matrix, influential, fitted, M, residual):
    """Plain-language warnings where the record does not determine a parameter.

    ``names``, ``ci`` and ``matrix`` are those of the estimated quantities,
    ``values`` all parameter and state values, ``fitted`` the simulated angle
    (rad), ``M`` the record (the input model's moment at its samples, N.m)
    and ``residual`` the whitened output error.
    """
    out = []
    a_max = float(np.max(np.abs(fitted)))
    for name, ok in zip(names, influential):
        if not ok:
            hint = ""
            if name in ("k", "alpha_0") and a_max <= values["alpha_0"]:
                hint = f" (|alpha| <= {a_max:.3g} rad never leaves the freeplay)"
            out.append(f"{name} has no influence on the angle in this record{hint}: not identifiable, "
                       f"fix it with --fix {name}=VALUE")
    for i, a in enumerate(names):
        for j in range(i + 1, len(names)):
            r = matrix[i][j]
            if r is not None and abs(r) > CORRELATION_LIMIT:
                out.append(f"{a} and {names[j]} are correlated (r = {r:+.4f}): the record does not "
                           f"separate them")
    for name in (n for n in names if n in PARAMETER_NAMES):  # a start state near 0 is no warning
        interval, value = ci.get(name), values[name]
        if interval is not None and interval[1] - interval[0] > abs(value):
            out.append(f"{name}: the 95 % interval [{interval[0]:.4g}, {interval[1]:.4g}] is wider "
                       f"than the estimate {value:.4g}: poorly determined")
    if not np.any(M):
        out.append("the input is zero (free vibration): only ratios to J are determined, fix one "
                   "parameter (e.g. --fix J=VALUE)")
    else:
        share, line = dominant_frequency_share(t=np.arange(M.size, dtype=float), M=M)
        if share > 0.95 and {"J", "k"} <= set(names):
            out.append(f"the input has a single frequency ({100 * share:.0f} % of its power in one line): "
                       f"J and k are separated only by transients and harmonics")
    rho = _lag1(residual)
    if abs(rho) > max(0.1, 4.0 / math.sqrt(residual.size)):
        out.append(f"the residual (whitened by the noise model) is not white (lag-1 autocorrelation {rho:.2f}): "
                   f"the model misses part of the record; the intervals are then too narrow")
    return out


# --- the whole identification ----------------------------------------------------

@dataclass(frozen=True)
class FitOptions:
    """How :func:`identify_record` fits (see :func:`identify` for each).

    Attributes
    ----------
    seed : int
    global_iterations, global_popsize : int
    global_window : float
        s.
    local_evaluations : int
    tolerance : float
    profile : bool
    time_limit : float
        s of wall time.
    """

    seed: int = 0
    global_iterations: int = 12
    global_popsize: int = 6
    global_window: float = 2.0
    local_evaluations: int = 100
    tolerance: float = 1e-10
    profile: bool = True
    time_limit: float = TIME_LIMIT

    def __post_init__(self):
        for name in ("global_iterations", "global_popsize", "local_evaluations"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < (name != "global_iterations"):
                raise ValueError(f"{name} must be a whole number >= {int(name != 'global_iterations')}, got {value!r}")
        for name in ("global_window", "tolerance", "time_limit"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {value!r}")


def _check_names(values, use):
    """Values by FMU name as floats; ValueError for a name identify does not estimate (``use``: "fix", "start")."""
    unknown = sorted(set(values) - set(PARAMETER_NAMES) - set(STATE_NAMES))
    if unknown:
        raise ValueError(f"cannot {use} {', '.join(unknown)}: identify estimates "
                         f"{', '.join(PARAMETER_NAMES + STATE_NAMES)}")
    return {name: float(value) for name, value in values.items()}


def identify(t, M, alpha, fixed=None, start=None, seed=0, global_iterations=12, global_popsize=6,
             global_window=2.0, local_evaluations=100, tolerance=1e-10, profile=True, workers=1, progress=False,
             held=False, time_limit=TIME_LIMIT):
    """Estimate the model's parameters from a record of moment and angle.

    Parameters
    ----------
    t : array_like
        Sample times, s, increasing (rows with values that are not finite,
        and outliers, are left out and said in the warnings).
    M : array_like
        Moment M_w applied to the wheel, N.m: samples of a continuous moment
        (see :mod:`.input_model`), or held over each sample step with ``held``.
    alpha : array_like
        Measured angle, rad.
    fixed : dict, optional
        Known values by FMU name (J, mu, k, alpha_0, M_TK0, M_TS0,
        alpha_start, alpha_dot_start); these are not estimated. The initial
        state is estimated unless fixed.
    start : dict, optional
        Starting values by FMU name (e.g. another fit's estimates) in place
        of the equation-error guess; with ``global_iterations=0`` the fit
        refines them.
    seed : int
        Seed of the global stage's numpy Generator.
    global_iterations, global_popsize : int
        Differential-evolution generations (0: no global stage) and
        population per free parameter.
    global_window : float
        Length (s) of the record's beginning the global stage fits.
    local_evaluations : int
        Most simulations of the whole record each least-squares fit may take
        (Jacobians not counted).
    tolerance : float
        Relative tolerance of the local stage's least squares (scipy's ftol,
        xtol and gtol).
    profile : bool
        Whether to profile M_TS0 (stage 4): without it M_TS0 has no
        interval and those of mu and M_TK0 are linearised at delta held
        (too narrow), in about two thirds of the time.
    workers : int
        Processes for the global stage and the Jacobian columns.
    progress : bool
        Show a progress bar (stage, simulations run) on stderr.
    held : bool
        The record's moment was held over each sample step (a record of an
        FMU run, the FMI rule), not sampled from a continuous moment.
    time_limit : float
        Wall time (s) after which no stage starts another batch of
        simulations: the fit stops at its best point, ``converged`` False.

    Returns
    -------
    dict
        JSON-able: ``estimates`` {name: value} (the six parameters, fixed
        ones included), ``ci95`` {name: [low, high] or None (fixed, or no
        influence)}, ``initial_state`` {``estimates``, ``ci95``},
        ``correlation`` {``names``, ``matrix`` (None where undefined; M_TS0,
        profiled, has none)}, ``residual_rms`` (rad), ``residual`` {``rms``,
        ``mean``, ``std`` (of the whitened residual), ``lag1_autocorrelation``
        (whitened), ``samples``, ``effective_samples`` (independent samples
        the noise model counts)}, ``chi2`` (the whitened sum of squares over
        the noise variance: about ``samples`` at the true parameters),
        ``converged`` (every least-squares fit converged, no bound hit),
        ``record`` (samples, span, gaps, the angle's ``noise`` and the
        ``input`` model: see :meth:`FitRecord.describe`),
        ``profile`` {``M_TS0``, ``chi2`` (sum of squares above the best, in
        s^2)} or None when M_TS0 is fixed, ``fixed``, ``warnings`` (list of
        str), ``method``, ``stages`` (the guesses, evaluations and seconds
        of each stage) and ``wall_s`` (the seconds it took).

    Raises
    ------
    ValueError
        In one line, for a record that cannot be fitted or a bad option.
    """
    options = FitOptions(seed=seed, global_iterations=global_iterations, global_popsize=global_popsize,
                         global_window=global_window, local_evaluations=local_evaluations, tolerance=tolerance,
                         profile=profile, time_limit=time_limit)
    started = time.perf_counter()
    record = prepare_fit_record(t, M, alpha, held=held)
    return identify_record(record, fixed, start, options, workers=workers, progress=progress, started=started)


def identify_record(record, fixed=None, start=None, options=FitOptions(), workers=1, progress=False, started=None):
    """:func:`identify` on a record already prepared (:func:`prepare_fit_record`): for several fits of one record.

    Parameters
    ----------
    record : FitRecord
    fixed, start : dict, optional
        As for :func:`identify`.
    options : FitOptions
    workers : int
    progress : bool
    started : float, optional
        ``time.perf_counter()`` the wall time and its bound count from (default: now).

    Returns
    -------
    dict
        As :func:`identify`.
    """
    from threadpoolctl import threadpool_limits
    from tqdm import tqdm

    fixed = _check_names(fixed or {}, "fix")
    start = _check_names(start or {}, "start from")
    started = time.perf_counter() if started is None else started
    if np.ptp(record.alpha) == 0.0:
        raise ValueError(f"alpha is constant ({record.alpha[0]:g}) over the whole record: the wheel does not move, "
                         "so the record shows none of the parameters")
    if np.ptp(record.input.moment) == 0.0 and "J" not in fixed:
        raise ValueError(f"the input moment is constant ({record.input.moment[0]:g} N.m) over the whole record (free "
                         "vibration): only ratios to J are determined; fix one parameter, e.g. --fix J=VALUE")
    warm_solver(record)
    # The matrices are small (samples x parameters): BLAS threads only contend, with the workers and
    # with each other, and slowed the linear algebra tenfold on a busy machine.
    with threadpool_limits(limits=1, user_api="blas"), \
            tqdm(file=sys.stderr, disable=not progress, unit="run", delay=PROGRESS_DELAY) as bar:
        runs = _Runs(workers, bar, started + options.time_limit)
        try:
            report = _estimate(record, fixed, start, options, runs)
        except StepError as e:  # the best point found cannot be stepped over the record: no fit
            raise ValueError(f"no fit: the best parameters found cannot be simulated over the record ({e}); "
                             f"does the angle respond to the moment?") from None
    report["wall_s"] = time.perf_counter() - started
    return report


def warm_solver(record):
    """The solver compiled (or loaded) and run once on ``record``'s input model, here: workers forked after it
    inherit its machine code, which each would otherwise load again on its first simulation (0.4 s)."""
    solver()
    simulate_input({"J": 1.0, "mu": 1.0, "k": 1.0, "alpha_0": 0.0, "M_TK0": 0.0, "M_TS0": 0.0},
                   record.head(min(MIN_SAMPLES, record.t.size)).input)


def _free_variables(fixed):
    """The optimizer's free variables given the fixed values (delta free unless M_TS0 is fixed)."""
    return [name for name in _VARIABLES
            if (name == "delta" and "M_TS0" not in fixed) or (name != "delta" and name not in fixed)]


def _estimate(record, fixed, start, options, runs):
    """The stages of :func:`identify` (see the module docstring) on a prepared record."""
    started = time.perf_counter()
    t = record.t
    runs.stage("first guess")
    guess = equation_error_guess(record, fixed)
    guess.update({name: value for name, value in _variables_of(start).items() if name in guess})
    guess.update(_variables_of(fixed))
    scales = _scales(guess, record.input.moment, record.alpha)
    M_TS0 = fixed.get("M_TS0")
    free = _free_variables(fixed)
    smooth = [name for name in free if name != "delta"]  # delta is searched on its own: _scan_delta
    if not smooth:
        raise ValueError("every parameter but M_TS0 and the initial state are fixed: free at least one of "
                         f"{', '.join(PARAMETER_NAMES[:5] + STATE_NAMES)}")
    stages = {"guess": _Problem(record, guess, (), M_TS0).parameters(())}
    state_free = [name for name in STATE_NAMES if name not in fixed]
    # The start state by least squares on the record's first quarter window, the guess held; not where the
    # start gives it (a whole record's optimum: the first quarter's state would misfit the rest).
    if state_free and not set(state_free) <= set(start):
        n = max(int(np.searchsorted(t, t[0] + 0.25 * options.global_window, side="right")), min(MIN_SAMPLES, t.size))
        runs.stage("start state")
        problem = _Problem(record.head(n), guess, state_free, M_TS0)
        guess = problem.values(_local_stage(problem, scales, 20, runs, 1e-6).x)
    horizons = _horizons(t, options.global_window)
    clock = time.perf_counter()
    model_free = [name for name in free if name not in STATE_NAMES]
    searched = options.global_iterations > 0 and bool(model_free)
    # The global search only where the guess leads to no fit at the noise level: of the record's beginning
    # (the first fit is then made from the search's point too, the better kept), or else of the whole
    # record (then the growing fits are made again from its point, the better kept).
    if searched and not start:
        guess = _plainer_start(record, guess, fixed, M_TS0, horizons[0])
        scales = _scales(guess, record.input.moment, record.alpha)  # J's bounds and the box about the start
    problem, first = _growing_fits(record, [guess], smooth, M_TS0, horizons[:1], scales, options, runs)
    early = searched and not _at_noise_level(first[0], record, horizons[0])
    if early:
        x = _global(record, guess, model_free, M_TS0, scales, options, runs, stages)
        problem, first = _growing_fits(record, [x, problem.values(first[0].x)], smooth, M_TS0, horizons[:1],
                                       scales, options, runs)
    problem, fits = _growing_fits(record, [problem.values(first[0].x)], smooth, M_TS0, horizons[1:], scales,
                                  options, runs) if len(horizons) > 1 else (problem, [])
    fits = [first[0], *fits]
    if searched and not early and not runs.out_of_time and not _at_noise_level(fits[-1], record, t.size):
        x = _global(record, guess, model_free, M_TS0, scales, options, runs, stages)
        again = _growing_fits(record, [x], smooth, M_TS0, horizons, scales, options, runs)
        reached, before = again[0].record.t.size, problem.record.t.size
        if reached > before or (reached == before and _ssr(again[1][-1]) < _ssr(fits[-1])):
            problem, fits = again[0], fits + again[1]
    if searched and "global" not in stages:
        stages["global"] = {"parameters": None, "evaluations": 0, "window": 0.0, "seconds": 0.0,
                            "skipped": "the guess's fits are at the noise level"}
    scanned, base = 0, problem.values(fits[-1].x)
    if problem.record.t.size < t.size:  # out of time before the whole record: its fit at the last point
        problem = _Problem(record, base, smooth, M_TS0)
        fits.append(_local_stage(problem, scales, 1, runs, options.tolerance))
    if "delta" in free and not runs.out_of_time:  # then once more on the whole record, from the best delta
        runs.stage("M_TS0 search")
        try:
            base["delta"], scanned = _scan_delta(_Problem(record, base, ("delta",)), scales["delta"], runs)
        except _OutOfTime:
            pass
        runs.stage("least squares at the best M_TS0")
        problem = _Problem(record, base, smooth, M_TS0)
        fits.append(_local_stage(problem, scales, options.local_evaluations, runs, options.tolerance))
    main = fits[-1]
    stages["local"] = {"evaluations": sum(f.nfev for f in fits) + scanned, "jacobians": sum(f.njev for f in fits),
                       "status": int(main.status), "message": main.message,
                       "seconds": time.perf_counter() - clock - stages.get("global", {}).get("seconds", 0.0)}
    points = [(problem, main)]
    if "delta" in free and options.profile and not runs.out_of_time:
        clock = time.perf_counter()
        runs.stage("M_TS0 profile")
        points = _profile_delta(problem, main, scales, runs)
        stages["profile"] = {"points": len(points), "evaluations": sum(f.nfev for _, f in points) - main.nfev,
                             "seconds": time.perf_counter() - clock}
    report = _report(points, scales, record, fixed)
    report["converged"] = bool(main.converged and not runs.out_of_time)
    if runs.out_of_time:
        report["warnings"].insert(0, f"the fit stopped at its wall-time bound of {options.time_limit:g} s before "
                                     f"converging: the estimates are the best point found (raise time_limit)")
    elif not main.converged:
        report["warnings"].insert(0, f"the local stage stopped after {main.nfev} evaluations before "
                                     f"converging: raise local_evaluations")
    report["warnings"][:0] = list(record.warnings)
    report["stages"] = {**stages, "seconds": time.perf_counter() - started}
    return report


def _plainer_start(record, guess, fixed, M_TS0, samples):
    """The guess, or the equation error's guess without freeplay and friction (the guess's state held),
    whichever fits the record's first ``samples`` better: one simulation each.

    The equation error's alpha_0 and M_TK0, biased by the noise, can put a
    fit's start far from a record that has neither effect (or little of
    them), where the least squares stops short and a global search would
    follow; the start without them is the linear model's, nested in every
    other.
    """
    none = {name: 0.0 for name in ("alpha_0", "M_TK0") if name not in fixed}
    if "M_TK0" in none and "M_TS0" not in fixed:  # (a fixed M_TK0 keeps the static friction it implies)
        none["M_TS0"] = 0.0
    if not none:
        return guess
    plain = equation_error_guess(record, {**fixed, **none})
    plain.update({**_variables_of({**fixed, **none}), **{name: guess[name] for name in STATE_NAMES}})
    head = record.head(samples)
    costs = [_Problem(head, candidate, (), M_TS0).cost(np.empty(0)) for candidate in (guess, plain)]
    return plain if costs[1] < costs[0] else guess


def _global(record, guess, model_free, M_TS0, scales, options, runs, stages):
    """The global stage on the record's first ``global_window`` seconds, from the guess: its point (all
    variables); what it did goes into ``stages["global"]``."""
    clock, t = time.perf_counter(), record.t
    n = max(int(np.searchsorted(t, t[0] + options.global_window, side="right")), min(MIN_SAMPLES, t.size))
    runs.stage(f"global search on {t[n - 1] - t[0]:.3g} s")
    window = _Problem(record.head(n), guess, model_free, M_TS0)
    x, evaluations = _global_stage(window, scales, options.global_iterations, options.global_popsize, options.seed,
                                   runs)
    stages["global"] = {"parameters": window.parameters(x), "evaluations": evaluations,
                        "window": float(t[n - 1] - t[0]), "seconds": time.perf_counter() - clock}
    return window.values(x)


def _growing_fits(record, starts, smooth, M_TS0, horizons, scales, options, runs):
    """Least squares on the growing ``horizons`` (sample counts), the first from each of ``starts`` (the
    better kept), each next one from the last: (the last problem, the fits in order)."""
    t, fits, problem = record.t, [], None
    for n in horizons:
        if runs.out_of_time and fits:
            break
        runs.stage(f"least squares on {t[n - 1] - t[0]:.3g} s")
        tried = []
        # A fit that only starts another (a shorter horizon; the whole record's where the M_TS0 search and a
        # last fit follow, M_TS0 free) needs its basin, not its last digits.
        last = n == t.size and M_TS0 is not None
        tolerance = options.tolerance if last else max(options.tolerance, _START_TOLERANCE)
        for start_values in starts:
            here = _Problem(record.head(n), start_values, smooth, M_TS0)
            tried.append((here, _local_stage(here, scales, options.local_evaluations, runs, tolerance)))
        problem, fit = min(tried, key=lambda pair: _ssr(pair[1]))
        fits.append(fit)
        starts = [problem.values(fit.x)]
    return problem, fits


def _at_noise_level(fit, record, samples):
    """Whether a fit's whitened sum of squares over ``samples`` is what the noise alone gives (chi2 within
    five of its standard deviations of N, and the noise estimate's own error); always for an exact record."""
    sigma = record.noise.sigma
    if sigma == 0.0:
        return True
    chi2 = _ssr(fit) / sigma ** 2
    return chi2 <= samples * (1.0 + 3.0 * record.noise.variance_error) + 5.0 * math.sqrt(2.0 * samples)


def _horizons(t, first):
    """Sample counts of the growing fits: the first ``2*first`` seconds, doubling, then all.

    A long record fitted at once from a guess made on its beginning falls
    into local minima (a small error in the natural frequency is a large
    phase error late in the record); each longer fit starts from the last.
    """
    counts, span = [], 2.0 * first
    while span < t[-1] - t[0]:
        counts.append(max(int(np.searchsorted(t, t[0] + span, side="right")), min(MIN_SAMPLES, t.size)))
        span *= 2.0
    return [*counts, t.size]


def _report(points, scales, record, fixed):
    """The JSON-able result (see :func:`identify`) of the fits ``points``: one (problem, fit), or the delta profile."""
    problem, fit = min(points, key=lambda point: _ssr(point[1]))
    names, cov, influential, s = _uncertainty(problem, fit.x, fit.jac, fit.fun, scales)
    values = {**problem.parameters(fit.x), **{n: problem.values(fit.x)[n] for n in STATE_NAMES}}
    with np.errstate(invalid="ignore", divide="ignore"):  # a variance below 0 by rounding: no correlation
        sd = np.sqrt(np.diag(cov))
        corr = cov / np.outer(sd, sd)
    matrix = [[None if not np.isfinite(r) else float(r) for r in row] for row in corr.tolist()]
    profiled = len(points) > 1
    samples = record.alpha.size
    limit = _limit(_ssr(fit), samples, fit.x.size + profiled)
    ci = _intervals(points, limit, s, scales, {n for n, ok in zip(names, influential) if ok})
    if profiled:  # M_TS0 is not in the Jacobian: its correlations are undefined
        names, influential = [*names, "M_TS0"], [*influential, ci["M_TS0"] is not None]
        matrix = [[*row, None] for row in matrix] + [[None] * len(names)]
    whitened = fit.fun
    fitted = problem.angle(fit.x)
    error = record.alpha - fitted
    rms = float(np.sqrt(np.mean(error ** 2)))
    sigma = record.noise.sigma
    report = {
        "estimates": {name: values[name] for name in PARAMETER_NAMES},
        "ci95": {name: ci.get(name) for name in PARAMETER_NAMES},
        "initial_state": {"estimates": {name: values[name] for name in STATE_NAMES},
                          "ci95": {name: ci.get(name) for name in STATE_NAMES}},
        "correlation": {"names": names, "matrix": matrix},
        "residual_rms": rms,
        "residual": {"rms": rms, "mean": float(error.mean()), "std": s,
                     "lag1_autocorrelation": _lag1(whitened), "samples": int(samples),
                     "effective_samples": record.noise.effective_size(samples)},
        "chi2": _ssr(fit) / sigma ** 2 if sigma > 0.0 else None,
        "record": record.describe(),
        "fixed": dict(fixed),
        "profile": None if not profiled else {
            "M_TS0": [point[0].parameters(point[1].x)["M_TS0"] for point in points],
            "chi2": [(_ssr(point[1]) - _ssr(fit)) / (s * s) for point in points]},
        "method": {"simulator": "phaseplane.model.exact (the FMU's exact solver), compiled with numba",
                   "input": record.input.kind,
                   "ci95": "linearised (s^2 (G^T G)^-1, Student t) at each point of the profile over "
                           "M_TS0 - M_TK0 inside its 95 % likelihood-ratio region, united" if profiled else
                           "linearised (s^2 (G^T G)^-1, Student t) at the optimum, M_TS0 - M_TK0 held",
                   "initial_state": "fixed" if set(STATE_NAMES) <= set(fixed) else "estimated"},
        "warnings": _warnings(names, values, ci, matrix, influential, fitted, record.input.moment, whitened),
    }
    return report


def fitted_angle(report, t, M=None, model=None):
    """The fitted model's angle (rad) at the record times, from a report of :func:`identify`.

    Parameters
    ----------
    report : dict
        Its ``estimates`` and ``initial_state``; ``record.input.kind`` says
        whether the moment was held (default: not).
    t, M : numpy.ndarray
        The record's times (s) and moment (N.m); or ``t`` a :class:`FitRecord` (``M`` then not needed).
    model : InputModel, optional
        The input model (default: made from ``t`` and ``M`` as :func:`identify` made it).
    """
    if isinstance(t, FitRecord):
        t, model = t.t, t.input
    if model is None:
        held = report.get("record", {}).get("input", {}).get("kind") == "held"
        model = _input_model_of(np.asarray(t, dtype=float), np.asarray(M, dtype=float), held)
    state = report["initial_state"]["estimates"]
    return simulate_input(report["estimates"], model, state["alpha_start"], state["alpha_dot_start"])


# The input models fitted_angle made last, by the record's bytes: a caller that compares many fits of one
# record (diagnose) makes its model once.
_MODELS, _MODELS_KEPT = {}, 4


def _input_model_of(t, M, held):
    key = (held, hashlib.blake2b(t.tobytes() + M.tobytes(), digest_size=16).digest())
    if key not in _MODELS:
        if len(_MODELS) >= _MODELS_KEPT:
            _MODELS.pop(next(iter(_MODELS)))
        _MODELS[key] = input_model(t, M, held=held)
    return _MODELS[key]
