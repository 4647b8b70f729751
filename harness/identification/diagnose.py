"""Which of freeplay and dry friction a record of moment and angle shows, and how sure that is.

The paper ends on Lissajous figures and Poincaré maps as a tool "to identify
the vibration reasons". :func:`diagnose` answers its two questions from a
record (one sine as in the paper, or any input):

1. *Nested models.* Four models are fitted to the angle
   (:func:`.estimate.identify`, J, mu, k and the initial state always free):
   linear (alpha_0 = M_TK0 = M_TS0 = 0), freeplay (no friction), friction
   (alpha_0 = 0) and both. Each is then refitted from the others' optima
   (the effects it lacks set to 0) where such a point fits it better, and a
   model that contains another is given at most that one's sum of squares:
   no fit is left in a poorer local minimum than another one reveals.
2. *Chaos.* Where the fitted motion is chaotic (a change of 1e-6 in J grows
   more than tenfold after the first two seconds) an output-error fit of
   the whole record is hopeless; the models are refitted to the record up
   to that horizon, and an effect must then be needed in both contexts.
3. *Likelihood ratio.* The best model by BIC is compared with itself with
   each effect toggled: LR is the change of the sum of squares, in units of
   the residual variance of the model with both. Without the effect LR is
   about chi^2 with 1 (freeplay) or 2 (friction) degrees of freedom, half of
   it at 0 (the parameters sit on their bound).
4. *Calls.* An effect is **present** when LR > PRESENT_LR (25: five standard
   deviations of one parameter), its estimate is above 0 (95 %) and it acts
   (the fitted motion reaches beyond the freeplay edges). It is **absent**
   when the record bounds it (95 %) below a size it would have shown: a
   tenth of the angle's amplitude for alpha_0, 5 % of the moment's amplitude
   for M_TK0, with LR or the estimate's own significance below ABSENT_LR
   (9). Otherwise it is **undecided** (None), with the reason: an angle that
   never leaves the freeplay, stays on one side of 0 or does not respond to
   the moment at all, a best model that misfits the record by more than the
   effect explains, or weak evidence.
5. *Confidence* of a call: the Schwarz (BIC) approximation of the posterior
   probability of the model the call chose, 1/(1 + exp(-(LR - dof*ln N)/2))
   for present, one minus that for absent.
6. *Features* the paper reads off its figures, as evidence: the flat tops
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
import multiprocessing
import sys
import time

import numpy as np
from scipy import signal, special

from .. import _validate
from ..analysis.harmonics import harmonics, thd
from ..analysis.poincare import classify_map, poincare_map
from ..model.model import StepError
from .compiled import solver
from ..analysis.forcing import forcing_frequency
from ..analysis.noise_model import estimate_noise
from .estimate import PROGRESS_DELAY, dominant_frequency_share, fitted_angle, identify

# The nested models: the parameters each holds at zero, and the effects each has.
MODELS = {"linear": {"alpha_0": 0.0, "M_TK0": 0.0, "M_TS0": 0.0}, "freeplay": {"M_TK0": 0.0, "M_TS0": 0.0},
          "friction": {"alpha_0": 0.0}, "both": {}}
_EFFECTS = {"linear": frozenset(), "freeplay": frozenset({"freeplay"}), "friction": frozenset({"dry_friction"}),
            "both": frozenset({"freeplay", "dry_friction"})}
# Free quantities of each: J, mu, k and the initial state, then alpha_0, M_TK0 and M_TS0 - M_TK0.
_FREE = {"linear": 5, "freeplay": 6, "friction": 7, "both": 8}
_DOF = {"freeplay": 1, "dry_friction": 2}
PRESENT_LR, ABSENT_LR = 25.0, 9.0
# The size below which a bounded effect counts as absent, relative to the angle's / the moment's amplitude.
FREEPLAY_RESOLUTION, FRICTION_RESOLUTION = 0.1, 0.05
# An angle whose motion is below this many noise deviations shows neither effect.
RESPONSE_SIGMAS = 5.0
# An input with this share of its power in one line is a single sine (Poincaré map, harmonics).
SINGLE_SINE_SHARE = 0.9
# The Poincaré map reads a period from this many points on.
MIN_MAP_POINTS = 8
# A stick phase of the fitted model: at least this many samples of constant angle.
_STICK_SAMPLES = 5
# The best model misfits when its residual exceeds the noise (third differences) by this factor;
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
# Rounds of refitting each model from the others' optima, and the gain (chi^2) a start must promise.
_CONSISTENCY_ROUNDS, _REFIT_GAIN = 2, 1.0


def diagnose(t, M, alpha, seed=0, workers=1, progress=False, held=False):
    """Whether freeplay and dry friction (stick-slip) are present in a record, with the evidence.

    Parameters
    ----------
    t : array_like
        Sample times, s, strictly increasing.
    M : array_like
        Moment M_w applied to the wheel, N.m (held over each sample step).
    alpha : array_like
        Measured angle, rad (white measurement noise allowed).
    seed : int
        Seed of the fits' global stage.
    workers : int
        Processes that fit models side by side (each fit in one process).
    progress : bool
        Show a progress bar over the fits on stderr.
    held : bool
        The moment was held over each sample step (a record of an FMU run); default: sampled from a continuous one.

    Returns
    -------
    dict
        JSON-able: ``freeplay`` and ``dry_friction`` (True, False, or None
        when the record cannot decide), ``confidence`` {same keys: the
        probability that the call is right, None if undecided},
        ``evidence`` {``freeplay``, ``dry_friction``: the call, the
        reason, the likelihood ratios, the estimate with its 95 % interval,
        the size the record resolves, and the features; ``models``: each
        model's chi^2, BIC, estimates and initial state; ``best_model``,
        ``sensitivity_growth``, ``fitted_until`` (s) and ``fitted_samples``
        (the part of the record fitted: all, unless the motion is chaotic),
        ``noise_sigma``, ``residual_sigma`` (rad), ``angle_amplitude``
        (rad), ``moment_amplitude`` (N.m), ``poincare``, ``thd``},
        ``warnings`` (list of str) and ``wall_s``.
    """
    from tqdm import tqdm

    t, M, alpha = _validate.record(t, min_samples=16, M=M, alpha=alpha)
    started = time.perf_counter()
    with tqdm(file=sys.stderr, disable=not progress, unit="fit", delay=PROGRESS_DELAY) as bar:
        fits = _fit_models(t, M, alpha, seed, workers, bar, held)
        growth, horizon = _sensitivity(t, M, fits[_best(fits)])
        if horizon < t[-1]:  # refit where the record is still predictable
            kept = t <= horizon
            fits = _fit_models(t[kept], M[kept], alpha[kept], seed, workers, bar, held)
    report = _calls(t, M, alpha, fits, growth, horizon)
    report["wall_s"] = time.perf_counter() - started
    return report


def _sensitivity(t, M, fit):
    """How fast nearby motions part: (growth, horizon).

    The fitted angle's change when J changes by a relative 1e-6, over
    MIN_HORIZON from the start and later: ``growth`` is how many times the
    largest change after exceeds the largest before, a few for a regular
    motion, thousands for a chaotic one, where an output-error fit of the
    whole record is hopeless (its optimum is a needle). ``horizon`` (s) is
    the time until which that factor stays below PREDICTABLE_GROWTH, or the
    record's end.
    """
    angle = fitted_angle(fit, t, M)
    perturbed = fitted_angle({**fit, "estimates": {**fit["estimates"], "J": fit["estimates"]["J"] * (1 + 1e-6)}},
                             t, M)
    change = np.abs(perturbed - angle)
    early = t < t[0] + MIN_HORIZON
    scale = max(float(np.max(change[early])), 1e-6 * _amplitude(angle), 1e-300)
    beyond = np.flatnonzero(~early & (change > PREDICTABLE_GROWTH * scale))
    return float(np.max(change) / scale), float(t[beyond[0]] if beyond.size else t[-1])


def _best(fits):
    """The model of least BIC (the simpler one on a tie)."""
    n = next(iter(fits.values()))["residual"]["samples"]
    ssr = _nested_ssr({name: _ssr(fit) for name, fit in fits.items()})
    s2 = ssr["both"] / max(n - _FREE["both"], 1)
    return min(fits, key=lambda name: (ssr[name] / s2 + _FREE[name] * math.log(n), _FREE[name]))


def _fit_models(t, M, alpha, seed, workers, bar, held):
    """The four models fitted (in ``workers`` processes, one fit each); then each refitted from another's
    optimum (the effects it lacks set to 0) wherever that point fits better than its own fit by more
    than _REFIT_GAIN (chi^2), so that no fit is left in a poorer local minimum than another one shows."""
    bar.set_description_str("diagnose: fitting the four models")
    with _fit_pool((t, M, alpha, seed, held), workers) as fit:
        fits = dict(zip(MODELS, fit([(name, {}) for name in MODELS])))
        bar.update(len(MODELS))
        gain = _REFIT_GAIN * estimate_noise(t, alpha).sigma ** 2
        for _ in range(_CONSISTENCY_ROUNDS):
            tasks = []
            for name, fixed in MODELS.items():
                for other in MODELS:
                    start = {**fits[other]["estimates"], **fits[other]["initial_state"]["estimates"], **fixed}
                    if other != name and _ssr_at(start, t, M, alpha, held) < _ssr(fits[name]) - gain:
                        tasks.append((name, {"start": start, "global_iterations": 0}))
            bar.set_description_str("diagnose: refitting from the other models' optima")
            improved = False
            for (name, _), refit in zip(tasks, fit(tasks)):
                if _ssr(refit) < _ssr(fits[name]) - gain:
                    fits[name], improved = refit, True
            bar.update(len(tasks))
            if not improved:
                break
    return fits


_WORKER_RECORD = None


def _init_worker(record):
    global _WORKER_RECORD
    _WORKER_RECORD = record


def _fit_task(task):
    return _fit(_WORKER_RECORD, task)


def _fit(record, task):
    """One model fitted to ``record = (t, M, alpha, seed, held)``: ``task = (model name, options of identify)``."""
    t, M, alpha, seed, held = record
    name, options = task
    # The M_TS0 profile (models with friction) is what finds their optimum on a single sine: mu, M_TK0
    # and M_TS0 trade against each other along a valley that least squares at one M_TS0 misses.
    return identify(t, M, alpha, fixed=MODELS[name], seed=seed, tolerance=_TOLERANCE, held=held, **options)


@contextlib.contextmanager
def _fit_pool(record, workers):
    """``fit(tasks)``: the fits of :func:`_fit_task`, in order, in ``workers`` processes (or here)."""
    if workers <= 1:
        yield lambda tasks: [_fit(record, task) for task in tasks]
        return
    solver()  # compiled (or loaded) here, before the workers are forked
    with multiprocessing.Pool(workers, _init_worker, (record,)) as pool:
        yield lambda tasks: pool.map(_fit_task, tasks, chunksize=1)


def _ssr(fit):
    return fit["residual"]["rms"] ** 2 * fit["residual"]["samples"]


def _ssr_at(values, t, M, alpha, held):
    """Sum of squared output errors (rad^2) of the model with ``values`` (parameters and initial state)."""
    report = {"estimates": values, "initial_state": {"estimates": values},
              "record": {"input": {"kind": "held" if held else "continuous"}}}
    try:
        error = fitted_angle(report, t, M) - alpha
    except StepError:
        return math.inf
    return float(error @ error)


def _calls(t, M, alpha, fits, growth, horizon):
    """The report of :func:`diagnose` from the four fits (reports of identify by model name) on the
    record up to ``horizon`` (s), the fitted motion's sensitivity ``growth`` (see :func:`_sensitivity`)."""
    warnings, t_end = [], t[-1]
    if horizon < t_end:
        warnings.append(f"the response is chaotic (the effect of a change of 1e-6 in J grows {growth:.0f} times "
                        f"after the first {MIN_HORIZON:g} s): the models are fitted to its first "
                        f"{horizon - t[0]:.3g} s only")
        kept = t <= horizon
        t, M, alpha = t[kept], M[kept], alpha[kept]
    n = alpha.size
    ssr = _nested_ssr({name: _ssr(fit) for name, fit in fits.items()})
    s2 = ssr["both"] / max(n - _FREE["both"], 1)
    angles = {name: fitted_angle(fit, t, M) for name, fit in fits.items()}
    best = _best(fits)
    sigma = estimate_noise(t, alpha).sigma
    scales = {"angle": _amplitude(angles[best]), "moment": _amplitude(M)}
    motion = math.sqrt(max(float(np.var(alpha)) - sigma * sigma, 0.0))
    responds = motion > RESPONSE_SIGMAS * sigma
    if not responds:
        warnings.append(f"the angle hardly responds to the moment (its motion is {motion / sigma:.1f} noise "
                        f"deviations): neither freeplay nor dry friction can be seen (a wheel held by static "
                        f"friction and a stiff shaft look the same)")
    residual_sigma = math.sqrt(s2)
    # A best model that leaves more than the noise: what it leaves unexplained, in the LR's units.
    misfit = None
    if residual_sigma > MISFIT_RATIO * sigma:
        misfit = (ssr[best] - (n - _FREE[best]) * sigma * sigma) / s2
        warnings.append(f"even the best model leaves a residual of {residual_sigma:.3g} rad against the noise's "
                        f"{sigma:.3g} rad: part of the record is not this model's; an effect counts only if it "
                        f"explains more than that part (chi2 {misfit:.0f})")
    tests = {effect: _test(effect, best, ssr, s2, chaotic=horizon < t_end) for effect in _DOF}
    evidence = {"freeplay": _freeplay(t, M, alpha, fits, angles, tests["freeplay"], best, scales, responds,
                                      misfit),
                "dry_friction": _friction(t, M, alpha, fits, angles, tests["dry_friction"], scales, sigma,
                                          responds, misfit)}
    calls, confidence = {}, {}
    for effect, found in evidence.items():
        calls[effect] = {"present": True, "absent": False}.get(found["call"])
        confidence[effect] = _confidence(effect, found, n)
        if found["call"] == "undecided" and responds:
            warnings.append(f"{effect.replace('_', ' ')}: {found['reason']}")
    decay_rate = 0.5 * fits[best]["estimates"]["mu"] / fits[best]["estimates"]["J"]
    evidence.update(models=_models(fits, ssr, s2, n), best_model=best, sensitivity_growth=growth,
                    fitted_until=float(t[-1]), fitted_samples=n, noise_sigma=sigma,
                    residual_sigma=residual_sigma, angle_amplitude=scales["angle"],
                    moment_amplitude=scales["moment"], **_periodic_features(t, M, alpha, sigma, decay_rate))
    return {"freeplay": calls["freeplay"], "dry_friction": calls["dry_friction"], "confidence": confidence,
            "evidence": evidence, "warnings": warnings}


def _nested_ssr(ssr):
    """Sums of squares made monotone in the nesting: a model fits at least as well as those it contains."""
    out = dict(ssr)
    out["freeplay"] = min(ssr["freeplay"], ssr["linear"])
    out["friction"] = min(ssr["friction"], ssr["linear"])
    out["both"] = min(ssr["both"], out["freeplay"], out["friction"])
    return out


def _amplitude(x):
    """Half the range between the 0.5 and 99.5 percentiles (robust to a few outliers)."""
    low, high = np.percentile(x, [0.5, 99.5])
    return float(0.5 * (high - low))


def _test(effect, best, ssr, s2, chaotic):
    """The likelihood-ratio test of ``effect``: the best model (BIC) against itself with the effect toggled.

    Returns {"without", "with": model names, "tested": which LR decides,
    "likelihood_ratio": LR of that pair, "likelihood_ratios": LR in both
    contexts ("without -> with")}. For
    a ``chaotic`` record, whose fits may fail, the LR is the smaller of the
    two contexts: the effect must be needed whatever the other one is.
    """
    pair = {}
    for name, effects in _EFFECTS.items():
        if effects ^ _EFFECTS[best] <= {effect}:
            pair["with" if effect in effects else "without"] = name
    ratios = {}
    for name, effects in _EFFECTS.items():
        if effect in effects:
            without = next(n for n, e in _EFFECTS.items() if e == effects - {effect})
            ratios[f"{without} -> {name}"] = (ssr[without] - ssr[name]) / s2
    lr = min(ratios.values()) if chaotic else (ssr[pair["without"]] - ssr[pair["with"]]) / s2
    tested = "the smaller of both contexts" if chaotic else f"{pair['without']} -> {pair['with']}"
    return {**pair, "tested": tested, "likelihood_ratio": lr, "likelihood_ratios": ratios}


def _evidence(test):
    return {"tested": test["tested"], "likelihood_ratio": test["likelihood_ratio"],
            "likelihood_ratios": test["likelihood_ratios"]}


def _freeplay(t, M, alpha, fits, angles, test, best, scales, responds, misfit):
    fit, angle, lr = fits[test["with"]], angles[test["with"]], test["likelihood_ratio"]
    alpha_0, ci = fit["estimates"]["alpha_0"], fit["ci95"]["alpha_0"]
    resolution = FREEPLAY_RESOLUTION * scales["angle"]
    reaches = float(np.max(np.abs(angle))) > alpha_0
    straddles = float(np.min(angle)) < -resolution and float(np.max(angle)) > resolution
    found = {"alpha_0": alpha_0, "alpha_0_ci95": ci, **_evidence(test), "resolution": resolution,
             "reaches_edges": reaches,
             "restoring_moment": _restoring_moment(t, M, alpha, fits[best], alpha_0, scales["angle"])}
    if not responds:
        call, reason = "undecided", "no response"
    elif not straddles:
        call, reason = "undecided", ("the angle stays on one side of 0: a freeplay cannot be told from an offset "
                                     "of the angle")
    else:
        call, reason = _decide("freeplay", lr, [ci], resolution, misfit)
        if call == "present" and not reaches:
            call, reason = "undecided", ("the angle stays inside the fitted freeplay: amplitude too small to reach "
                                         "the freeplay edges, freeplay cannot be told from a missing spring")
    return {"call": call, "reason": reason, **found}


def _friction(t, M, alpha, fits, angles, test, scales, sigma, responds, misfit):
    fit, lr, without = fits[test["with"]], test["likelihood_ratio"], test["without"]
    M_TK0, M_TS0 = fit["estimates"]["M_TK0"], fit["estimates"]["M_TS0"]
    ci, ci_static = fit["ci95"]["M_TK0"], fit["ci95"]["M_TS0"]
    resolution = FRICTION_RESOLUTION * scales["moment"]
    found = {"M_TK0": M_TK0, "M_TK0_ci95": ci, "M_TS0": M_TS0, "M_TS0_ci95": ci_static, **_evidence(test),
             "resolution": resolution,
             "stick_phases": _stick_phases(t, alpha, angles[test["with"]], angles[without], sigma),
             "static_friction_acts_above": _reversal_moment(M, angles[without], fits[without])}
    if not responds:
        call, reason = "undecided", "no response"
    else:
        call, reason = _decide("dry_friction", lr, [ci, ci_static], resolution, misfit)
    return {"call": call, "reason": reason, **found}


# Each effect's parameter, unit and resolution in words, for the calls' reasons.
_WORDS = {"freeplay": ("alpha_0", "rad", "a tenth of the angle's amplitude",
                       "amplitude too small to reach the freeplay edges"),
          "dry_friction": ("M_TK0", "N.m", "5 % of the moment's amplitude",
                           "the friction does not show beside the viscous damping")}


def _decide(effect, lr, intervals, resolution, misfit):
    """(call, reason) from the likelihood ratio and the 95 % intervals of the effect's parameters.

    ``intervals``: the main parameter's first (alpha_0; M_TK0), then any
    other that shows the effect (M_TS0); None where a parameter has no
    influence. Present: LR > PRESENT_LR and some interval above 0 (and,
    with a misfit, LR above it). Absent: the main interval below the
    ``resolution`` and either LR < ABSENT_LR or the estimate within three
    of its standard errors of 0 (the staircase of a stick-slip fit can lift
    LR a little where the linearised interval says nothing is there).
    """
    name, unit, size, unseen = _WORDS[effect]
    what = effect.replace("_", " ")
    ci = intervals[0]
    if lr > PRESENT_LR and any(i is not None and i[0] > 0.0 for i in intervals) and (misfit is None or lr > misfit):
        return "present", f"LR {lr:.0f} > {PRESENT_LR:g}, the estimate above 0 (95 %): the record needs the {what}"
    if misfit is not None:
        return "undecided", _MISFIT.format(lr=lr, misfit=misfit)
    if ci is None:
        return "undecided", f"{name} has no influence on the fitted angle ({unseen}): the {what} cannot be seen"
    if ci[1] > resolution:
        return "undecided", (f"the record bounds {name} only below {ci[1]:.3g} {unit} (95 %), more than {size} "
                             f"({resolution:.3g} {unit})")
    estimate, error = 0.5 * (ci[0] + ci[1]), (ci[1] - ci[0]) / (2.0 * 1.96)
    if lr < PRESENT_LR and (lr < ABSENT_LR or (estimate / error) ** 2 < ABSENT_LR):
        return "absent", (f"{name} < {ci[1]:.3g} {unit} (95 %), below {size} ({resolution:.3g} {unit}); "
                          f"LR {lr:.1f}")
    return "undecided", f"weak evidence: LR {lr:.1f}, {name} in [{ci[0]:.3g}, {ci[1]:.3g}] {unit} (95 %)"


def _confidence(effect, found, samples):
    """BIC approximation of the probability that the call is right; None if undecided."""
    if found["call"] == "undecided":
        return None
    present = float(special.expit(0.5 * (found["likelihood_ratio"] - _DOF[effect] * math.log(samples))))
    return present if found["call"] == "present" else 1.0 - present


def _models(fits, ssr, s2, n):
    return {name: {"chi2": ssr[name] / s2, "free": _FREE[name], "bic": ssr[name] / s2 + _FREE[name] * math.log(n),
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
        stuck = np.concatenate(phases)
        found.update(longest_s=float(max(t[p[-1] + 1] - t[p[0]] for p in phases)),
                     record_from_fit_sigmas=_rms(alpha[stuck] - fitted[stuck]) / sigma,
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
    a, v, acc = (signal.savgol_filter(alpha, window, min(3, window - 1), deriv=d, delta=dt) for d in range(3))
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


def _single_sine_frequency(t, M):
    """The forcing frequency (rad/s, :func:`phaseplane.analysis.forcing.forcing_frequency`) of a single-sine
    input, None for any other."""
    share, line = dominant_frequency_share(t, M)
    if share < SINGLE_SINE_SHARE or line <= 0.0:
        return None
    try:
        return forcing_frequency(t, M).omega
    except ValueError:
        return None


def _periodic_features(t, M, alpha, sigma, decay_rate):
    """Poincaré map reading and THD of the steady response, for a single-sine input.

    The steady part starts five decay times (``decay_rate`` = mu/(2 J) of
    the best model, 1/s) after the record's start, at most at its middle; a
    map of fewer than MIN_MAP_POINTS points is no reading.
    """
    omega = _single_sine_frequency(t, M)
    if omega is None:
        return {"poincare": None, "thd": None}
    steady = t[0] + min(5.0 / decay_rate if decay_rate > 0.0 else math.inf, 0.5 * (t[-1] - t[0]))
    try:
        points = poincare_map(t, M, alpha, omega, t_transient=steady)[0]
        response = harmonics(t, alpha, omega, n=5, t_transient=steady)
    except ValueError:  # not one whole forcing period in the steady part
        return {"poincare": None, "thd": None}
    reading = classify_map(points, noise_sigma=(0.0, sigma)) if len(points) >= MIN_MAP_POINTS else None
    return {"poincare": {"omega": omega, "steady_from": float(steady), "points": len(points),
                         "classification": None if reading is None else reading["classification"],
                         "period": None if reading is None else reading["period"]},
            "thd": float(thd(response.amplitude))}
