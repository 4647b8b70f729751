"""Which of freeplay and dry friction a record of moment and angle shows, and how sure that is.

The paper ends on Lissajous figures and Poincaré maps as a tool "to identify
the vibration reasons". :func:`diagnose` answers its two questions from a
record (one sine as in the paper, or any input), and never calls an effect
the record cannot show:

0. *The record.* It is prepared once, as every fit of it sees it
   (:func:`.estimate.prepare_fit_record`): checked and cleaned as every
   reader's is (rows that are not finite and outliers left out and
   reported, impossible time stamps refused), its noise (kind, size,
   correlation) estimated, and the moment between the samples modelled
   (a continuous moment sampled, or held with ``held``); a periodic input
   is simulated through a gap, any other leaves the longest stretch
   without one to fit. A moment that does not vary is refused (there is
   nothing the wheel responds to). An angle that moves less than
   RESPONSE_SIGMAS noise deviations decides nothing, and is not fitted.
1. *Nested models.* Four models are fitted to the angle
   (:func:`.estimate.identify_record`, J, mu, k and the initial state always free):
   linear (alpha_0 = M_TK0 = M_TS0 = 0), freeplay (no friction), friction
   (alpha_0 = 0) and both. Each is then refitted from the others' optima
   (the effects it lacks set to 0) where such a point fits it better, and
   from its own where its least squares stopped before converging.
2. *Converged fits only.* A model that contains another fits the record at
   least as well (its optimum can be the other's): the sums of squares must
   be ordered so, within ORDER_TOLERANCE units of the likelihood ratio.
   Where refitting (at most _CONSISTENCY_ROUNDS rounds, none started after
   REFIT_SHARE of the time limit) leaves them out of order, the effect is
   undecided: "fits did not converge"; so too where a fit that decides it
   stopped short of its optimum and converging could overturn the call
   (a fit stopped short fits at most as well as its optimum: the model with
   the effect stopped short leaves LR a lower bound, so a present call
   stands, the model without it an upper bound, so an absent call stands).
3. *Chaos.* Where the fitted motion is chaotic (a change of 1e-6 in J grows
   more than tenfold after the first two seconds) an output-error fit of
   the whole record is hopeless; the models are refitted to the record up
   to that horizon, and an effect must then be needed in both contexts.
4. *Likelihood ratio.* The best model by BIC is compared with itself with
   each effect toggled: LR is the change of the sum of squares the fits
   minimise (the output error whitened by the noise model: for AR(1)
   noise its innovations, independent) in units of the residual variance
   of the model with both, times the share of independent samples left
   where whitening cannot make them so (a quantised angle's error, which
   changes only where the encoder steps: :meth:`NoiseModel.effective_size`
   over N): N samples worth only N_eff independent ones move the sum of
   squares by N/N_eff times what independent noise would. Without the
   effect LR is then about chi^2 with 1 (freeplay) or 2 (friction) degrees
   of freedom, however long the record and whatever the noise's
   correlation. The 95 % intervals of the estimates are widened by
   sqrt(N/N_eff) for the same reason (for AR(1) noise N_eff = N: the fits'
   intervals already count it).
5. *The record's resolution.* An effect smaller than what the rest of the
   record is uncertain about cannot be told from it, whatever the
   statistics say:

   - freeplay: outside the band, a dead zone alpha_0 is the linear spring
     k alpha plus the square wave -k alpha_0 sgn(alpha). A linear fit
     absorbs its first harmonic into a softer k; what is left is its third
     harmonic, 4/(3 pi) alpha_0/A ~ 0.4 alpha_0/A of the spring moment at
     the angle amplitude A. At alpha_0 = A/10 that is 4 %: the size of the
     model errors a measured record carries (a moment column noisy by
     1-5 %, the moment between samples reconstructed, the encoder's steps),
     so the floor is a tenth of the angle's amplitude, and never below the
     encoder's step;
   - dry friction: M_TK0 sgn(alpha') enters the equation of motion as a
     moment, beside the measured one; it is told from an error of the
     moment column only when larger than that error, up to 5 % of the
     moment's amplitude for a transducer: the floor is 5 % of the moment's
     amplitude.

   Amplitudes are half the range between the 0.5 and 99.5 percentiles (of
   the best model's angle, of the moment).
6. *Calls.* An effect is **present** when LR > PRESENT_LR (25: five standard
   deviations of one parameter), its estimate's interval is above 0 (95 %),
   the estimate is above the floor, and it acts (the fitted motion reaches
   beyond the freeplay edges); LR above PRESENT_LR (or the estimate three
   standard errors above 0) but the estimate below the floor is undecided,
   "the effect is below the record's resolution". It is
   **absent** when the record bounds it (95 %) below the floor, with LR or
   the estimate's own significance below ABSENT_LR (9), the best model
   determines J and k, and the model with the effect held at the floor
   (refitted) fits worse by FLOOR_LR (:func:`_check_absent`). Otherwise it is
   **undecided** (None), with the reason: an angle that never leaves the
   freeplay, stays on one side of 0 or does not respond to the moment at
   all, fits that did not converge, a best model that misfits the record by
   more than the effect explains, or weak evidence.
7. *Confidence* of a call: the probability that it is right. Present
   claims that the record needs the effect and that it is above the floor:
   the product of the Schwarz (BIC) approximation of the posterior
   probability of the model with the effect against the one without,
   1/(1 + exp(-(LR - dof ln N_eff)/2)), and of Phi((estimate - floor)/se),
   se from the widened 95 % interval. Absent claims only that the effect is
   below the floor (an effect too small to resolve is absent for this
   record): Phi((floor - estimate)/se). benchmarks/diagnose_confusion.py
   checks it on measured records made outside the project: of the calls at
   confidence >= 0.99, the share right.
8. *Features* the paper reads off its figures, as evidence: the flat tops
   where the wheel sticks (the fitted friction model's stick phases, where
   the record's angle follows it and not the model without friction), the
   slope change of the restoring moment across the dead zone (stiffness
   inside and outside it, estimated from the record), the smallest net
   moment at a velocity reversal (a static friction below it would never
   act), the stroboscopic Poincaré map's reading and the harmonic
   distortion of the steady response (single-sine input).
"""

import contextlib
import math
import os
import signal
import sys
import time
from types import SimpleNamespace

import numpy as np
from scipy import special, stats
from scipy.signal import savgol_filter

from .. import _validate
from ..analysis.forcing import forcing_frequency
from ..analysis.harmonics import harmonics, thd
from ..analysis.poincare import classify_map, poincare_map
from ..defaults import DIAGNOSE_TIME_LIMIT
from ..model.model import StepError
from ..process_pool import ProcessPool, WorkerDied
from .estimate import (PROGRESS_DELAY, FitOptions, fitted_angle, identify_record, longest_stretch, prepare_fit_record,
                       warm_solver)

# The nested models: the parameters each holds at zero, and the effects each has.
MODELS = {"linear": {"alpha_0": 0.0, "M_TK0": 0.0, "M_TS0": 0.0}, "freeplay": {"M_TK0": 0.0, "M_TS0": 0.0},
          "friction": {"alpha_0": 0.0}, "both": {}}
_EFFECTS = {"linear": frozenset(), "freeplay": frozenset({"freeplay"}), "friction": frozenset({"dry_friction"}),
            "both": frozenset({"freeplay", "dry_friction"})}
# Which model contains which (one effect more): (smaller, bigger).
_NESTED = (("linear", "freeplay"), ("linear", "friction"), ("freeplay", "both"), ("friction", "both"))
# Free quantities of each: J, mu, k and the initial state, then alpha_0, M_TK0 and M_TS0 - M_TK0.
_FREE = {"linear": 5, "freeplay": 6, "friction": 7, "both": 8}
# The order the fits are handed to the workers: the costliest first (more free quantities, and the M_TS0
# search of the models with friction), so that the workers finish together (longest processing time first).
_BY_COST = sorted(MODELS, key=_FREE.get, reverse=True)
# The model that contains every other: its first fit has no global stage of its own (it starts from the
# others' optima, which had theirs, in the refits); too poor a fit of it can only hide an effect, which
# the checks of the absent calls catch, never make one appear.
_BIGGEST = max(_EFFECTS, key=lambda name: len(_EFFECTS[name]))
_DOF = {"freeplay": 1, "dry_friction": 2}
PRESENT_LR, ABSENT_LR = 25.0, 9.0
# The record's resolution (module docstring, 5): shares of the angle's and of the moment's amplitude.
FREEPLAY_RESOLUTION, FRICTION_RESOLUTION = 0.1, 0.05
_BELOW_RESOLUTION = "the effect is below the record's resolution"
# Rows a record needs.
MIN_SAMPLES = 20
# An angle whose motion is below this many noise deviations shows neither effect.
RESPONSE_SIGMAS = 5.0
# An input with this share of its power in its first harmonic is a single sine (Poincaré map, harmonics).
SINGLE_SINE_SHARE = 0.9
# The Poincaré map reads a period from this many points on.
MIN_MAP_POINTS = 8
# A stick phase of the fitted model: at least this many samples of constant angle.
_STICK_SAMPLES = 5
# The best model misfits when its residual exceeds the noise by this factor;
# then an effect counts only if it explains more than the misfit, and none is called absent.
MISFIT_RATIO = 1.1
_MISFIT = ("LR {lr:.0f} against a misfit of the best model of chi2 {misfit:.0f}: what the record needs cannot be "
           "told from what no model fits")
# A fitted motion whose sensitivity grows more than this after its first MIN_HORIZON (s) is not
# predictable further (see _sensitivity).
PREDICTABLE_GROWTH, MIN_HORIZON = 10.0, 2.0
# Least-squares tolerance of the fits: their sums of squares to about 0.01 of the noise variance, ample
# against the thresholds of the calls (and half the time of identify's default).
_TOLERANCE = 1e-6
# Rounds of refitting each model from the others' optima (and from its own, where not converged), and the
# gain (in units of the LR) a start must promise.
_CONSISTENCY_ROUNDS, _REFIT_GAIN = 3, 1.0
# An absent call needs the model with the effect held at the resolution to fit worse by this many units of
# the LR (chi^2 with 1 degree of freedom, 95 %): :func:`_check_absent`.
FLOOR_LR = 3.84
_PARAMETER = {"freeplay": "alpha_0", "dry_friction": "M_TK0"}
# Nested sums of squares count as ordered within this many units of the LR (far below ABSENT_LR).
ORDER_TOLERANCE = 1.0
# The share of the time limit (defaults.DIAGNOSE_TIME_LIMIT) after which no refit starts (the fits then
# decide what they can).
REFIT_SHARE = 0.6
# The share of the time left at which a fit stops itself at its best point (unconverged), before the alarm.
_OWN_STOP = 0.9


def diagnose(t, M, alpha, seed=0, workers=None, progress=False, time_limit=DIAGNOSE_TIME_LIMIT, held=False):
    """Whether freeplay and dry friction (stick-slip) are present in a record, with the evidence.

    Parameters
    ----------
    t : array_like
        Sample times, s, increasing (gaps, rows not finite and outliers allowed: see the module docstring).
    M : array_like
        Moment M_w applied to the wheel, N.m, varying.
    alpha : array_like
        Measured angle, rad (measurement noise allowed: white, coloured, quantised).
    seed : int
        Seed of the fits' global stage.
    workers : int, optional
        Processes that fit models side by side (each fit in one process);
        default: one per model, at most the CPU count.
    progress : bool
        Show a progress bar over the fits on stderr.
    time_limit : float
        Seconds the fits may take in all (no refit starts after
        REFIT_SHARE of them); a model not fitted within it leaves both
        effects undecided, "fits did not converge".
    held : bool
        The moment was held over each sample step (a record of an FMU
        run, the FMI rule); default: sampled from a continuous moment
        (:mod:`.input_model`).

    Returns
    -------
    dict
        JSON-able: ``freeplay`` and ``dry_friction`` (True, False, or None
        when the record cannot decide), ``confidence`` {same keys: the
        probability that the call is right, None if undecided},
        ``evidence`` {``freeplay``, ``dry_friction``: the call, the
        reason, the likelihood ratios, the estimate with its 95 % interval
        (widened for correlated noise), the size the record resolves, and
        the features; ``models``: each model's chi^2, BIC, estimates,
        initial state and whether its fit converged; ``ordered`` (the
        nested sums of squares in order), ``best_model``,
        ``sensitivity_growth``, ``fitted_from`` and ``fitted_until`` (s)
        and ``fitted_samples`` (the part of the record fitted: all, unless
        it has gaps in a moment that is not periodic or the motion is
        chaotic), ``input`` (the input model, :meth:`FitRecord.describe`),
        ``noise`` {``kind``,
        ``sigma``, ``correlation_time``, ``quantum``} and ``noise_sigma``,
        ``effective_samples``, ``residual_sigma`` (rad, of the whitened residuals),
        ``angle_amplitude`` (rad), ``moment_amplitude`` (N.m),
        ``poincare``, ``thd``}, ``warnings`` (list of str) and ``wall_s``.

    Raises
    ------
    ValueError
        In one line, for a record that cannot be read (too few rows, time
        stamps no clock gives, mostly damage, a moment that does not vary).
    """
    from tqdm import tqdm

    started = time.perf_counter()
    workers = min(len(MODELS), os.cpu_count() or 1) if workers is None else _validate.count(workers, "workers")
    time_limit = _validate.positive(time_limit, "time_limit")
    record = _prepare(t, M, alpha, held)
    t, alpha, noise, warnings = record.t, record.alpha, record.noise, list(record.warnings)
    motion = math.sqrt(max(float(np.var(alpha)) - noise.sigma ** 2, 0.0))
    if _still(alpha, noise) or not motion > RESPONSE_SIGMAS * noise.sigma:
        report = _undecided(record, _unresponsive(alpha, noise, motion), warnings)
    else:
        limits = (time.monotonic() + REFIT_SHARE * time_limit, time.monotonic() + time_limit)
        whole = record
        # Always in worker processes, even one: a fit is stopped at the limit wherever it is (a simulation
        # included), which only ending its process can do. One pool for all the fits of a record.
        with tqdm(file=sys.stderr, disable=not progress, unit="fit", delay=PROGRESS_DELAY) as bar, \
                contextlib.ExitStack() as pools:
            pool = pools.enter_context(ProcessPool(workers, payload=(record, seed, limits[1])))
            fits = _fit_models(pool, record, bar, limits)
            if all(isinstance(fit, dict) for fit in fits.values()):
                growth, horizon = _sensitivity(record, fits[_best(fits, noise)])
                if horizon < t[-1]:  # refit where the record is still predictable
                    record = record.head(int(np.searchsorted(t, horizon, side="right")))
                    pool.close()
                    pool = pools.enter_context(ProcessPool(workers, payload=(record, seed, limits[1])))
                    fits = _fit_models(pool, record, bar, limits)
            failed = {name: fit or f"fit did not finish within the time limit ({time_limit:g} s)"
                      for name, fit in fits.items() if not isinstance(fit, dict)}
            if failed:
                reasons = "; ".join(f"the {name} model's {why}" for name, why in failed.items())
                report = _undecided(record, f"fits did not converge: {reasons}", warnings)
            else:
                report = _calls(record, fits, growth, whole.t[-1], warnings)
                _check_absent(pool, record, fits, report, limits[1])
    report["wall_s"] = time.perf_counter() - started
    return report


def _prepare(t, M, alpha, held):
    """The record as every fit of it sees it (:func:`.estimate.prepare_fit_record`, once for all the fits)."""
    record = prepare_fit_record(t, M, alpha, held=held)
    if np.ptp(record.M) == 0:
        raise ValueError(f"the moment M_w is constant ({record.M[0]:g} N.m) over the whole record: diagnose tells "
                         "the effects from the response to a moment that varies")
    return record


def _unresponsive(alpha, noise, motion):
    """Why an angle that does not respond to the moment decides nothing."""
    if _still(alpha, noise):
        return (f"the wheel does not move: the angle stays at {alpha[0]:.6g} rad over the whole record (stuck, or a "
                f"shaft too stiff to show)")
    return (f"the angle hardly responds to the moment (its motion is {motion / max(noise.sigma, 1e-300):.1f} noise "
            f"deviations): neither freeplay nor dry friction can be seen (a wheel held by static friction and a "
            f"stiff shaft look the same)")


def _still(alpha, noise):
    """Whether the angle stays put: constant (to rounding), or within one step of its encoder."""
    return float(np.ptp(alpha)) <= max(noise.quantum, 1e-12 * float(np.max(np.abs(alpha))))


def _undecided(record, reason, warnings):
    """The report that decides nothing, for ``reason``, without fits (an angle that does not respond, fits
    that did not finish)."""
    t, alpha, noise = record.t, record.alpha, record.noise
    warnings.append(reason)
    found = {"call": "undecided", "reason": reason}
    return {"freeplay": None, "dry_friction": None, "confidence": {"freeplay": None, "dry_friction": None},
            "evidence": {"freeplay": dict(found), "dry_friction": dict(found), "models": {}, "best_model": None,
                         "fitted_from": float(t[0]), "fitted_until": float(t[-1]), "fitted_samples": int(t.size),
                         "input": record.input.describe(), "noise": noise.as_dict(), "noise_sigma": float(noise.sigma),
                         "angle_amplitude": _amplitude(alpha), "poincare": None, "thd": None},
            "warnings": warnings}


def _sensitivity(record, fit):
    """How fast nearby motions part: (growth, horizon).

    The fitted angle's change when J changes by a relative 1e-6, over
    MIN_HORIZON from the start and later: ``growth`` is how many times the
    largest change after exceeds the largest before, a few for a regular
    motion, thousands for a chaotic one, where an output-error fit of the
    whole record is hopeless (its optimum is a needle). ``horizon`` (s) is
    the time until which that factor stays below PREDICTABLE_GROWTH, or the
    record's end.
    """
    t = record.t
    angle = fitted_angle(fit, record)
    perturbed = fitted_angle({**fit, "estimates": {**fit["estimates"], "J": fit["estimates"]["J"] * (1 + 1e-6)}},
                             record)
    change = np.abs(perturbed - angle)
    early = t < t[0] + MIN_HORIZON
    scale = max(float(np.max(change[early])), 1e-6 * _amplitude(angle), 1e-300)
    beyond = np.flatnonzero(~early & (change > PREDICTABLE_GROWTH * scale))
    return float(np.max(change) / scale), float(t[beyond[0]] if beyond.size else t[-1])


def _units(fits, noise):
    """(samples N, independent samples N_eff, the sum of squares (rad^2) worth one unit of the LR).

    The unit is the residual variance of the model with both effects (the
    least whitened sum of squares over N - 8) times N/N_eff (module
    docstring, 4), N_eff the samples the whitened residuals are worth
    (:func:`_independent`): N where whitening made them independent, so
    that no correlation is counted twice.
    """
    n = next(iter(fits.values()))["residual"]["samples"]
    n_eff = _independent(noise, n)
    least = min(_ssr(fit) for fit in fits.values())
    return n, n_eff, max(least / max(n - _FREE["both"], 1), 1e-300) * n / n_eff


def _independent(noise, n):
    """Independent samples that ``n`` whitened residuals (:meth:`NoiseModel.whiten`) are worth.

    All of them for AR(1) noise, whose whitened residuals are its
    innovations; the noise model's effective size where whitening leaves
    the residuals as they are (a quantised angle's error changes only where
    the encoder steps).
    """
    return float(n) if noise.kind == "ar1" else noise.effective_size(n)


def _best(fits, noise):
    """The model of least BIC (the simpler one on a tie)."""
    n, n_eff, unit = _units(fits, noise)
    ssr = _nested_ssr({name: _ssr(fit) for name, fit in fits.items()})
    return min(fits, key=lambda name: (ssr[name] / unit + _FREE[name] * math.log(n_eff), _FREE[name]))


def _fit_models(pool, record, bar, limits):
    """The four models fitted (in the workers of ``pool``, one fit each), then refitted until consistent.

    Each is refitted from the best of the other models' optima (the effects
    it lacks set to 0) where that point fits better than its own fit by more
    than _REFIT_GAIN units of the LR, else from its own optimum where its
    least squares stopped before converging; rounds go on while a refit
    improves something or the nested sums of squares are out of order, at
    most _CONSISTENCY_ROUNDS of them. A refit is one least squares of the
    whole record from its start (no global stage, no growing windows: the
    start is already a whole record's optimum), and never from a start
    tried before. ``limits`` = (no round starts after,
    no fit runs after), time.monotonic() s: a fit cut by the second is None,
    one that fails the str of :func:`_fit` (a refit cut or failed leaves the
    model its fit). ``pool``: a ProcessPool whose payload is ``(record, seed, limits[1])``.
    """
    noise = record.noise
    bar.set_description_str("diagnose: fitting the four models")
    warm_solver(record)  # before the workers are forked
    counter = SimpleNamespace(update=bar.update)  # a tqdm bar of no total has no truth value
    refit = {"global_iterations": 0, "global_window": max(float(record.t[-1] - record.t[0]), 1e-9)}
    tried = set()
    first = [(name, {} if name != _BIGGEST else {"global_iterations": 0}) for name in _BY_COST]
    fits = {**dict.fromkeys(MODELS), **_run(pool, first, counter, limits[1])}
    for _ in range(_CONSISTENCY_ROUNDS):
        if not all(isinstance(fit, dict) for fit in fits.values()) or time.monotonic() > limits[0]:
            break
        gain = _REFIT_GAIN * _units(fits, noise)[2]
        tasks = []
        for name in _BY_COST:
            fixed = MODELS[name]
            # the best of the other optima as this model's start, if it promises the gain; else its own
            starts = [{**_optimum(fits[other]), **fixed} for other in MODELS if other != name]
            cost, start = min(((_ssr_at(s, record), i, s) for i, s in enumerate(starts)))[::2]
            if cost >= _ssr(fits[name]) - gain:
                start = None if _converged(fits[name]) else _optimum(fits[name])
            key = None if start is None else (name, tuple(sorted(start.items())))
            if key is not None and key not in tried:
                tried.add(key)
                tasks.append((name, {"start": start, **refit}))
        if not tasks:
            break
        bar.set_description_str("diagnose: refitting from the other models' optima")
        improved = False
        for name, new in _run(pool, tasks, counter, limits[1]).items():
            if isinstance(new, dict) and _ssr(new) < _ssr(fits[name]) - gain or (
                    not _converged(fits[name]) and _converged(new) and _ssr(new) <= _ssr(fits[name]) + gain):
                fits[name], improved = new, True
        if not improved and not _disorder(fits, noise):
            break
    return fits


def _run(pool, tasks, counter, limit):
    """{model name: fit} of the ``tasks`` (one per model) that finished before ``limit`` (time.monotonic() s)."""
    done = {}
    try:
        for (name, _), fit in pool.as_completed(_fit_in_worker, tasks, progress=counter):
            done[name] = fit
    except WorkerDied:  # ended by its alarm (_fit_in_worker); the pool's other workers with it
        if time.monotonic() < limit:
            raise
    return done


def _fit_in_worker(record, task):
    """:func:`_fit` in a worker process, which the kernel ends (SIGALRM, default action) at the time limit."""
    signal.signal(signal.SIGALRM, signal.SIG_DFL)
    signal.setitimer(signal.ITIMER_REAL, max(record[2] - time.monotonic(), 1e-3))
    try:
        return _fit(record, task)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)


def _fit(record, task):
    """One model fitted to ``record = (FitRecord, seed, time limit)``: ``task = (model name, {"start": a
    start or None, FitOptions fields})``; a str saying why where the fit fails.

    The one call of the fits (:func:`.estimate.identify_record`): what diagnose needs of it is a report with
    ``estimates``, ``ci95``, ``initial_state``, ``chi2``, ``record.noise``, ``residual`` {``rms``,
    ``samples``} and ``converged``. The fit stops itself, unconverged, at _OWN_STOP of the time left (the
    alarm of :func:`_fit_in_worker` is for a simulation that never returns).
    """
    fit_record, seed, limit = record
    name, options = task
    options = dict(options)
    start, fixed = options.pop("start", None), options.pop("fixed", None) or MODELS[name]
    options = FitOptions(seed=seed, tolerance=_TOLERANCE, time_limit=max(_OWN_STOP * (limit - time.monotonic()), 1e-3),
                         **options)
    try:
        return identify_record(fit_record, fixed=fixed, start=start, options=options)
    except (StepError, ValueError) as e:  # the fit led the solver where it cannot step: no fit, and why
        return f"fit failed ({e})"


def _converged(fit):
    """Whether the fit converged (its least squares, within every bound: identify's ``converged``)."""
    return bool(fit["converged"])


def _optimum(fit):
    """A fit's parameters and initial state, as a start of another fit."""
    return {**fit["estimates"], **fit["initial_state"]["estimates"]}


def _disorder(fits, noise):
    """The nested pairs (smaller, bigger) whose bigger model fits worse by more than ORDER_TOLERANCE units of the LR."""
    unit = _units(fits, noise)[2]
    return [(small, big) for small, big in _NESTED if _ssr(fits[big]) > _ssr(fits[small]) + ORDER_TOLERANCE * unit]


def _ssr(fit):
    """The sum of squares the fit minimised (rad^2): its output error whitened by the noise model."""
    if fit["chi2"] is None:  # an exact record (no noise): nothing to whiten
        return fit["residual"]["rms"] ** 2 * fit["residual"]["samples"]
    return fit["chi2"] * fit["record"]["noise"]["sigma"] ** 2


def _ssr_at(values, record):
    """:func:`_ssr` of the model with ``values`` (parameters and initial state) on the prepared ``record``."""
    try:
        error = fitted_angle({"estimates": values, "initial_state": {"estimates": values}}, record) - record.alpha
    except StepError:
        return math.inf
    whitened = record.noise.whiten(error, record.t)
    return float(whitened @ whitened)


def _calls(record, fits, growth, t_end, warnings):
    """The report of :func:`diagnose` from the four fits (reports of identify by model name) of the
    prepared ``record`` (up to the horizon of a chaotic motion: before ``t_end``, s, the whole record's end),
    the fitted motion's sensitivity ``growth`` (see :func:`_sensitivity`)."""
    t, M, alpha, noise = record.t, record.M, record.alpha, record.noise
    chaotic = t[-1] < t_end
    if chaotic:
        warnings.append(f"the response is chaotic (the effect of a change of 1e-6 in J grows {growth:.0f} times "
                        f"after the first {MIN_HORIZON:g} s): the models are fitted to its first "
                        f"{t[-1] - t[0]:.3g} s only")
    n, n_eff, unit = _units(fits, noise)
    ssr = _nested_ssr({name: _ssr(fit) for name, fit in fits.items()})
    angles = {name: fitted_angle(fit, record) for name, fit in fits.items()}
    best = _best(fits, noise)
    sigma = noise.sigma
    context = {"scales": {"angle": _amplitude(angles[best]), "moment": _amplitude(M)}, "noise": noise,
               "widen": math.sqrt(n / n_eff), "unconverged": _unconverged(fits, noise), "chaotic": chaotic}
    residual_sigma = math.sqrt(ssr["both"] / max(n - _FREE["both"], 1))
    # A best model that leaves more than the noise: what it leaves unexplained, in the LR's units.
    context["misfit"] = None
    if residual_sigma > MISFIT_RATIO * sigma:
        context["misfit"] = (ssr[best] - (n - _FREE[best]) * sigma * sigma) / unit
        warnings.append(f"even the best model leaves a residual of {residual_sigma:.3g} rad against the noise's "
                        f"{sigma:.3g} rad: part of the record is not this model's; an effect counts only if it "
                        f"explains more than that part (chi2 {context['misfit']:.0f})")
    tests = {effect: _test(effect, best, ssr, unit, chaotic=chaotic) for effect in _DOF}
    evidence = {"freeplay": _freeplay(t, M, alpha, fits, angles, tests["freeplay"], best, context),
                "dry_friction": _friction(t, M, alpha, fits, angles, tests["dry_friction"], context)}
    calls, confidence = {}, {}
    for effect, found in evidence.items():
        calls[effect] = {"present": True, "absent": False}.get(found["call"])
        confidence[effect] = _confidence(effect, found, n_eff)
        if found["call"] == "undecided":
            warnings.append(f"{effect.replace('_', ' ')}: {found['reason']}")
    decay_rate = 0.5 * fits[best]["estimates"]["mu"] / fits[best]["estimates"]["J"]
    evidence.update(models=_models(fits, ssr, unit, n_eff), ordered=not _disorder(fits, noise), best_model=best,
                    sensitivity_growth=growth, fitted_from=float(t[0]), fitted_until=float(t[-1]), fitted_samples=n,
                    input=record.input.describe(), noise=noise.as_dict(), noise_sigma=sigma,
                    effective_samples=n_eff, residual_sigma=residual_sigma,
                    angle_amplitude=context["scales"]["angle"], moment_amplitude=context["scales"]["moment"],
                    **_periodic_features(record, decay_rate))
    return {"freeplay": calls["freeplay"], "dry_friction": calls["dry_friction"], "confidence": confidence,
            "evidence": evidence, "warnings": warnings}


def _check_absent(pool, record, fits, report, limit):
    """Each absent call of ``report`` checked by a fit at the resolution (module docstring, 6); undecided where
    that fit is not worse by FLOOR_LR.

    "Absent" claims the effect is below the resolution; the linearised
    interval that says so can be too narrow where the effect's parameter
    sits at 0, a kink of the friction law (the staircase of sgn): the model
    with the effect is refitted with its parameter held at the resolution
    (one least squares from its optimum), and must fit the record worse by
    more than FLOOR_LR units of the LR. Nor is an effect absent where the
    best model leaves J or k undetermined (95 % interval reaching 0): the
    fits then follow the record's dynamic stiffness at the forcing
    frequency, and a bound on the effect holds only for their wrong J and k.
    """
    evidence, noise = report["evidence"], record.noise
    unit = _units(fits, noise)[2]
    tasks, models = [], {}
    best = fits[evidence["best_model"]]
    loose = [name for name in ("J", "k") if best["ci95"][name] is None or best["ci95"][name][0] <= 0.0]
    for effect, parameter in _PARAMETER.items():
        if evidence[effect]["call"] != "absent":
            continue
        if loose:
            _undecide(report, effect, f"weak evidence: the best model's {' and '.join(loose)} "
                                      f"{'is' if len(loose) == 1 else 'are'} not determined by the record (95 % "
                                      f"interval reaching 0): no bound on {parameter} holds")
            continue
        models[effect] = next(n for n, e in _EFFECTS.items() if e == _EFFECTS[evidence["best_model"]] | {effect})
        floor = {parameter: evidence[effect]["resolution"]}
        tasks.append((effect, {"start": {**_optimum(fits[models[effect]]), **floor},
                               "fixed": {**MODELS[models[effect]], **floor}, "global_iterations": 0,
                               "profile": False, "global_window": max(float(record.t[-1] - record.t[0]), 1e-9)}))
    if not tasks:
        return
    held = _run(pool, tasks, SimpleNamespace(update=lambda n: None), limit)
    for effect, parameter in _PARAMETER.items():
        if effect not in models:
            continue
        found, fit = evidence[effect], held.get(effect)
        lr = (_ssr(fit) - _ssr(fits[models[effect]])) / unit if isinstance(fit, dict) else None
        found["likelihood_ratio_at_resolution"] = lr
        if lr is None or lr < FLOOR_LR:
            why = "did not finish" if lr is None else f"fits worse by LR {lr:.1f} only"
            _undecide(report, effect, f"weak evidence: the record does not bound {parameter} below the resolution "
                                      f"({found['resolution']:.3g}): the {models[effect]} model held there {why}")


def _undecide(report, effect, reason):
    """An effect's call in ``report`` made undecided, for ``reason``."""
    found = report["evidence"][effect]
    found["call"], found["reason"], report[effect], report["confidence"][effect] = "undecided", reason, None, None
    report["warnings"].append(f"{effect.replace('_', ' ')}: {reason}")


_STOPPED_SHORT = "its least squares stopped before converging"


def _unconverged(fits, noise):
    """Model name -> why its fit cannot be used (not converged, or worse than a model it contains)."""
    out = {name: _STOPPED_SHORT for name, fit in fits.items() if not _converged(fit)}
    for small, big in _disorder(fits, noise):
        out.setdefault(big, f"it fits worse than the {small} model it contains (sum of squares "
                            f"{_ssr(fits[big]):.4g} against {_ssr(fits[small]):.4g} rad^2)")
    return out


def _nested_ssr(ssr):
    """Sums of squares made monotone in the nesting (within ORDER_TOLERANCE: _disorder tells the rest)."""
    out = dict(ssr)
    out["freeplay"] = min(ssr["freeplay"], ssr["linear"])
    out["friction"] = min(ssr["friction"], ssr["linear"])
    out["both"] = min(ssr["both"], out["freeplay"], out["friction"])
    return out


def _amplitude(x):
    """Half the range between the 0.5 and 99.5 percentiles (robust to a few outliers)."""
    low, high = np.percentile(x, [0.5, 99.5])
    return float(0.5 * (high - low))


def _test(effect, best, ssr, unit, chaotic):
    """The likelihood-ratio test of ``effect``: the best model (BIC) against itself with the effect toggled.

    Returns {"without", "with": model names, "tested": which LR decides,
    "likelihood_ratio": LR of that pair, "likelihood_ratios": LR in both
    contexts ("without -> with")}; ``unit``: the sum of squares worth one
    unit of LR (:func:`_units`). For a ``chaotic`` record, whose fits may
    fail, the LR is the smaller of the two contexts: the effect must be
    needed whatever the other one is.
    """
    pair = {}
    for name, effects in _EFFECTS.items():
        if effects ^ _EFFECTS[best] <= {effect}:
            pair["with" if effect in effects else "without"] = name
    ratios = {}
    for name, effects in _EFFECTS.items():
        if effect in effects:
            without = next(n for n, e in _EFFECTS.items() if e == effects - {effect})
            ratios[f"{without} -> {name}"] = (ssr[without] - ssr[name]) / unit
    lr = min(ratios.values()) if chaotic else (ssr[pair["without"]] - ssr[pair["with"]]) / unit
    tested = "the smaller of both contexts" if chaotic else f"{pair['without']} -> {pair['with']}"
    return {**pair, "tested": tested, "likelihood_ratio": lr, "likelihood_ratios": ratios}


def _evidence(test):
    return {"tested": test["tested"], "likelihood_ratio": test["likelihood_ratio"],
            "likelihood_ratios": test["likelihood_ratios"]}


def _widened(estimate, ci, factor):
    """A 95 % interval [low, high] widened about ``estimate`` by ``factor`` (None stays None)."""
    if ci is None:
        return None
    return [estimate - factor * (estimate - ci[0]), estimate + factor * (ci[1] - estimate)]


def _not_converged(test, context, call):
    """The reason ``call`` ("present" or "absent") from an effect's test cannot stand, or None: a fit it compares
    did not converge, and converging could overturn the call.

    A least squares stopped short of its optimum fits at most as well as
    the optimum: where the model with the effect stopped short, LR is a
    lower bound (a present call stands); where the model without it did,
    an upper bound (an absent call stands). A fit worse than a model it
    contains, and any unconverged fit of a chaotic record (whose LR is the
    smaller of two contexts), stand for nothing.
    """
    for name, bound in ((test["with"], "present"), (test["without"], "absent")):
        why = context["unconverged"].get(name)
        if why is None or (why == _STOPPED_SHORT and call == bound and not context["chaotic"]):
            continue
        return f"fits did not converge: the {name} model's fit cannot be used ({why})"
    return None


def _standing(call, reason, test, context):
    """{"call", "reason"}: the call, or undecided where the fits it rests on did not converge (:func:`_not_converged`)."""
    unusable = _not_converged(test, context, call) if call != "undecided" else None
    return {"call": "undecided", "reason": unusable} if unusable else {"call": call, "reason": reason}


def _freeplay(t, M, alpha, fits, angles, test, best, context):
    fit, angle, lr = fits[test["with"]], angles[test["with"]], test["likelihood_ratio"]
    alpha_0 = fit["estimates"]["alpha_0"]
    ci = _widened(alpha_0, fit["ci95"]["alpha_0"], context["widen"])
    amplitude, noise = context["scales"]["angle"], context["noise"]
    resolution = max(FREEPLAY_RESOLUTION * amplitude, noise.quantum)
    reaches = float(np.max(np.abs(angle))) > alpha_0
    straddles = float(np.min(angle)) < -resolution and float(np.max(angle)) > resolution
    found = {"alpha_0": alpha_0, "alpha_0_ci95": ci, **_evidence(test), "resolution": resolution,
             "reaches_edges": reaches, "restoring_moment": _restoring_moment(t, M, alpha, fits[best], alpha_0,
                                                                             amplitude)}
    if not straddles:
        call, reason = "undecided", ("the angle stays on one side of 0: a freeplay cannot be told from an offset "
                                     "of the angle")
    elif fit["estimates"]["k"] * amplitude < FRICTION_RESOLUTION * context["scales"]["moment"]:
        call, reason = "undecided", (f"the wheel never meets a spring: the fitted k*A = "
                                     f"{fit['estimates']['k'] * amplitude:.3g} N.m is below 5 % of the moment's "
                                     f"amplitude (the angle stays inside a freeplay wider than its motion, or there "
                                     f"is no spring): a freeplay cannot be told from a missing spring")
    else:
        call, reason = _decide("freeplay", lr, alpha_0, [ci], resolution, context["misfit"])
        if call == "present" and not reaches:
            call, reason = "undecided", ("the angle stays inside the fitted freeplay: amplitude too small to reach "
                                         "the freeplay edges, freeplay cannot be told from a missing spring")
    return {**_standing(call, reason, test, context), **found}


def _friction(t, M, alpha, fits, angles, test, context):
    fit, lr, without = fits[test["with"]], test["likelihood_ratio"], test["without"]
    M_TK0, M_TS0 = fit["estimates"]["M_TK0"], fit["estimates"]["M_TS0"]
    ci = _widened(M_TK0, fit["ci95"]["M_TK0"], context["widen"])
    ci_static = _widened(M_TS0, fit["ci95"]["M_TS0"], context["widen"])
    resolution = FRICTION_RESOLUTION * context["scales"]["moment"]
    found = {"M_TK0": M_TK0, "M_TK0_ci95": ci, "M_TS0": M_TS0, "M_TS0_ci95": ci_static, **_evidence(test),
             "resolution": resolution,
             "stick_phases": _stick_phases(t, alpha, angles[test["with"]], angles[without], context["noise"].sigma),
             "static_friction_acts_above": _reversal_moment(M, angles[without], fits[without])}
    call, reason = _decide("dry_friction", lr, M_TK0, [ci, ci_static], resolution, context["misfit"])
    return {**_standing(call, reason, test, context), **found}


# Each effect's parameter, unit and resolution in words, for the calls' reasons.
_WORDS = {"freeplay": ("alpha_0", "rad", "a tenth of the angle's amplitude",
                       "amplitude too small to reach the freeplay edges"),
          "dry_friction": ("M_TK0", "N.m", "5 % of the moment's amplitude",
                           "the friction does not show beside the viscous damping")}


def _decide(effect, lr, estimate, intervals, resolution, misfit):
    """(call, reason) from the likelihood ratio, the estimate and the 95 % intervals of the effect's parameters.

    ``intervals``: the main parameter's first (alpha_0; M_TK0), then any
    other that shows the effect (M_TS0); None where a parameter has no
    influence. Present: LR > PRESENT_LR, some interval above 0, the
    ``estimate`` (alpha_0; M_TK0) at or above the ``resolution`` and, with a
    misfit, LR above it; the same with the estimate below the resolution
    is undecided (_BELOW_RESOLUTION), as is an estimate three standard
    errors above 0 and bounded below the resolution whatever LR. Absent:
    the main interval below the ``resolution`` and either LR < ABSENT_LR
    or the estimate within three of its standard errors of 0, whatever LR:
    the kink of the friction law at 0 lifts LR (to 40-50 on noisy records
    without friction) where the interval says nothing is there, and
    :func:`_check_absent` refits the model with the effect at the
    resolution before the call stands.
    """
    name, unit, size, unseen = _WORDS[effect]
    what = effect.replace("_", " ")
    ci = intervals[0]
    below = (f"{_BELOW_RESOLUTION}: LR {lr:.0f}, but {name} = {estimate:.3g} {unit} is below {size} "
             f"({resolution:.3g} {unit})")
    if lr > PRESENT_LR and any(i is not None and i[0] > 0.0 for i in intervals) and (misfit is None or lr > misfit):
        if estimate < resolution:
            return "undecided", below
        return "present", (f"LR {lr:.0f} > {PRESENT_LR:g}, the estimate above 0 (95 %) and above {size}: the record "
                           f"needs the {what}")
    if misfit is not None:
        return "undecided", _MISFIT.format(lr=lr, misfit=misfit)
    if ci is None:
        return "undecided", f"{name} has no influence on the fitted angle ({unseen}): the {what} cannot be seen"
    if ci[1] > resolution:
        return "undecided", (f"the record bounds {name} only below {ci[1]:.3g} {unit} (95 %), more than {size} "
                             f"({resolution:.3g} {unit})")
    centre, error = 0.5 * (ci[0] + ci[1]), (ci[1] - ci[0]) / (2.0 * 1.96)
    if lr < ABSENT_LR or (centre / error) ** 2 < ABSENT_LR:
        return "absent", (f"{name} < {ci[1]:.3g} {unit} (95 %), below {size} ({resolution:.3g} {unit}); "
                          f"LR {lr:.1f}")
    return "undecided", below  # significant (three standard errors above 0), bounded below the resolution


def _confidence(effect, found, n_eff):
    """The probability that the call is right (module docstring, 7); None if undecided."""
    if found["call"] == "undecided":
        return None
    needed = float(special.expit(0.5 * (found["likelihood_ratio"] - _DOF[effect] * math.log(n_eff))))
    estimate, ci = found[_WORDS[effect][0]], found[f"{_WORDS[effect][0]}_ci95"]
    error = max((ci[1] - ci[0]) / (2.0 * 1.96), 1e-300) if ci is not None else math.inf
    margin = (estimate - found["resolution"]) / error
    if found["call"] == "present":
        return needed * float(stats.norm.cdf(margin))
    return float(stats.norm.cdf(-margin))


def _models(fits, ssr, unit, n_eff):
    return {name: {"chi2": ssr[name] / unit, "free": _FREE[name],
                   "bic": ssr[name] / unit + _FREE[name] * math.log(n_eff), "converged": _converged(fit),
                   "estimates": fit["estimates"], "ci95": fit["ci95"],
                   "initial_state": {"estimates": fit["initial_state"]["estimates"]}}
            for name, fit in fits.items()}


# --- features ----------------------------------------------------------------------

def _stick_phases(t, alpha, fitted, without, sigma):
    """Flat tops: where the fitted friction model sticks, does the record stay flat and the linear model miss it?

    The fitted model is stuck over a sample step when its angle does not
    change at all; its stick phases are the runs of at least _STICK_SAMPLES
    such samples. Over them, the rms difference of the record from the
    fitted model and from the best model without friction, in noise
    deviations: about 1 and clearly more than 1 when the record shows flat
    tops.
    """
    still = np.flatnonzero(np.diff(fitted) == 0.0)
    phases = [run for run in np.split(still, np.flatnonzero(np.diff(still) > 1) + 1) if run.size >= _STICK_SAMPLES]
    found = {"stuck_fraction": float(still.size / max(alpha.size - 1, 1)), "phases": len(phases),
             "longest_s": None, "record_from_fit_sigmas": None, "record_from_model_without_sigmas": None}
    if phases:
        found["longest_s"] = float(max(t[p[-1] + 1] - t[p[0]] for p in phases))
    if phases and sigma > 0.0:  # (an exact record has no noise to count in)
        stuck = np.concatenate(phases)
        found.update(record_from_fit_sigmas=_rms(alpha[stuck] - fitted[stuck]) / sigma,
                     record_from_model_without_sigmas=_rms(alpha[stuck] - without[stuck]) / sigma)
    return found


def _rms(x):
    return math.sqrt(float(np.mean(x * x)))


def _reversal_moment(M, angle, fit):
    """Smallest |M_net| (N.m) at a velocity reversal of a model without friction.

    A static friction below it would never hold the wheel in this record.
    """
    e = fit["estimates"]
    velocity = np.diff(angle)
    reversals = np.flatnonzero(velocity[:-1] * velocity[1:] < 0.0) + 1
    if reversals.size == 0:
        return None
    spring = e["k"] * np.sign(angle[reversals]) * np.maximum(np.abs(angle[reversals]) - e["alpha_0"], 0.0)
    return float(np.min(np.abs(M[reversals] - spring)))


def _restoring_moment(t, M, alpha, fit, alpha_0, amplitude):
    """Stiffness of the restoring moment estimated from the record inside and outside the dead zone, N.m/rad.

    The spring moment is what the equation of motion leaves, M - J a'' -
    mu a' - M_TK0 sgn(a') (J, mu, M_TK0 of ``fit``; a, a', a'' from a cubic
    Savitzky-Golay filter over a tenth of its natural period), where the
    wheel moves clearly; its slope against alpha is fitted inside the band
    |alpha| < w and outside it (an offset per side: k*(alpha -+ alpha_0)),
    w the fitted ``alpha_0``, or a third of the ``amplitude`` where that is
    below the resolution. Freeplay shows as a slope near 0 inside and k
    outside; a linear spring as one slope.
    """
    e = fit["estimates"]
    dt = float(np.median(np.diff(t)))
    period = 2.0 * math.pi * math.sqrt(e["J"] / e["k"]) if e["k"] > 0.0 else t[-1] - t[0]
    window = min(max(7, 2 * round(0.05 * period / dt) + 1), alpha.size - (1 - alpha.size % 2))
    a, v, acc = (savgol_filter(alpha, window, min(3, window - 1), deriv=d, delta=dt) for d in range(3))
    spring = M - e["J"] * acc - e["mu"] * v - e["M_TK0"] * np.sign(v)
    moving = np.abs(v) > 0.2 * np.percentile(np.abs(v), 90)
    band = alpha_0 if alpha_0 > FREEPLAY_RESOLUTION * amplitude else amplitude / 3.0
    inside, outside = moving & (np.abs(a) < band), moving & (np.abs(a) > band)

    def slope(mask, columns):
        if np.count_nonzero(mask) < 20:
            return None
        design = np.column_stack([a[mask], *(c[mask] for c in columns)])
        return float(np.linalg.lstsq(design, spring[mask], rcond=None)[0][0])
    return {"band": float(band), "slope_inside": slope(inside, [np.ones_like(a)]),
            "slope_outside": slope(outside, [np.sign(a)]), "samples_inside": int(np.count_nonzero(inside))}


def _periodic_features(record, decay_rate):
    """Poincaré map reading and THD of the steady response, for a single-sine input.

    The input is a single sine when its periodic fit
    (:func:`phaseplane.analysis.forcing.forcing_frequency`) holds
    SINGLE_SINE_SHARE of its variance in the first harmonic. The steady
    part starts five decay times (``decay_rate`` = mu/(2 J) of the best
    model, 1/s) after the record's start, at most at its middle; a map of
    fewer than MIN_MAP_POINTS points is no reading. Both are read on the
    longest stretch without a gap (the map interpolates between samples).
    """
    first, end = longest_stretch(record.t, record.gaps)
    t, M, alpha, noise = record.t[first:end], record.M[first:end], record.alpha[first:end], record.noise
    none = {"poincare": None, "thd": None}
    try:
        forcing = forcing_frequency(t, M)
    except ValueError:  # not a periodic input
        return none
    if 0.5 * forcing.amplitude ** 2 < SINGLE_SINE_SHARE * float(np.var(M)):
        return none
    omega = forcing.omega
    steady = t[0] + min(5.0 / decay_rate if decay_rate > 0.0 else math.inf, 0.5 * (t[-1] - t[0]))
    try:
        points = poincare_map(t, M, alpha, omega, t_transient=steady)[0]
        response = harmonics(t, alpha, omega, n=5, t_transient=steady)
    except ValueError:  # not one whole forcing period in the steady part
        return none
    reading = classify_map(points, noise_sigma=(0.0, noise.sigma)) if len(points) >= MIN_MAP_POINTS else None
    return {"poincare": {"omega": omega, "steady_from": float(steady), "points": len(points),
                         "classification": None if reading is None else reading["classification"],
                         "period": None if reading is None else reading["period"]},
            "thd": float(thd(response.amplitude))}
