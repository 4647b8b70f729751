"""What a measured record carries besides the motion: gaps in its time stamps, outliers, damaged rows.

Every reader of a measured record (``analyze``, ``identify``, ``diagnose``)
starts with :func:`prepare_record`: it refuses what cannot be read, in one
line naming the problem (too few rows, time stamps that do not increase or
that no clock of a mechanical test gives, a column that is constant where a
motion is needed, a record that is mostly damage), leaves out the rows that
are not measurements (a value that is not finite, an outlier) and says so,
and reports the gaps (rows missing) for the readings to respect.

- :func:`find_gaps`: a step between time stamps longer than
  :data:`phaseplane.analysis.sampling.GAP_FACTOR` times the typical step around it;
- :func:`find_outliers`: samples far from the running median of their
  neighbours, beyond what the noise (its model, :mod:`.noise_model`) and
  the motion's own course allow, and values absurdly far from the whole
  record.
"""

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import maximum_filter, median_filter, minimum_filter

from .. import _validate
from .noise_model import _estimate_noise
from .sampling import gap_steps

# Outliers: half-width (samples) of the running median that stands for the motion (bursts up to it are found).
OUTLIER_HALF_WIDTH = 4
# A sample is an outlier beyond this many standard deviations of the noise from the motion (white noise alone
# departs by less than 5 in a million samples), plus OUTLIER_COURSE times what the motion itself moves over the
# window (a sample at a peak departs from its neighbours' median by up to that).
OUTLIER_SIGMAS, OUTLIER_COURSE = 6.0, 1.5
# A first pass, before the noise is known: this many times the departures' own scale (from their lower
# quartile, which holds while fewer than three quarters of the samples are outliers; it reads low where the
# motion outruns the noise, hence the margin).
ROUGH_SIGMAS = 20.0
# The lower quartile of |x - running median of running median| for Gaussian noise of unit deviation.
DEPARTURE_QUARTILE = 0.186
# A value farther from the record's median than this many times the range of its central 98 % is an outlier
# whatever its neighbours (a run of them longer than the running median's half-width included).
GROSS_FACTOR = 1e3
# At most this share of a column's samples may be left out: beyond it, the running median that tells outliers
# from the motion (the majority of each window good) no longer holds, and the record is mostly damage.
MAX_LEFT_OUT = 0.2
# Time stamps: the steps and span a clock of a mechanical test gives (s), and the largest rounding of a time
# stamp, as a share of the step.
MIN_STEP, MAX_SPAN = 1e-9, 1e9
CLOCK_DIGITS = 1e-2
# Samples a record needs.
MIN_SAMPLES = 20
# Times listed in a warning at most.
LISTED = 5


@dataclass(frozen=True)
class Gap:
    """Rows missing between two samples: ``start`` (s, the last sample before) and ``length`` (s, to the next)."""

    start: float
    length: float

    def as_dict(self):
        return {"start": self.start, "length": self.length}


@dataclass(frozen=True)
class MeasuredRecord:
    """A record checked and prepared for reading (:func:`prepare_record`).

    Attributes
    ----------
    t : numpy.ndarray
        Sample times, s, strictly increasing, the rows left out removed.
    columns : dict of numpy.ndarray
        The signals by name, finite, on ``t``.
    gaps : tuple of Gap
        Rows missing (in the record as given, or left out in a run).
    left_out : dict
        Column name -> times (s) of its samples left out (not finite or outliers); a row is left out whole.
    noise : dict
        Column name -> its :class:`~phaseplane.analysis.noise_model.NoiseModel`.
    warnings : tuple of str
        What was left out and the gaps, in words.
    """

    t: np.ndarray
    columns: dict
    gaps: tuple
    left_out: dict
    noise: dict
    warnings: tuple


def find_gaps(t):
    """The gaps of a sampling, in time order (see :func:`phaseplane.analysis.sampling.gap_steps`).

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times, s, strictly increasing.

    Returns
    -------
    tuple of Gap
    """
    t = np.asarray(t, dtype=float)
    where = np.flatnonzero(gap_steps(t))
    return tuple(Gap(float(t[i]), float(t[i + 1] - t[i])) for i in where)


def spans_gap(gaps, start, end):
    """Whether each interval [start, end] (s, arrays) overlaps one of ``gaps`` (its open inside)."""
    start, end = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
    hit = np.zeros(np.broadcast(start, end).shape, dtype=bool)
    for gap in gaps:
        hit |= (start < gap.start + gap.length) & (end > gap.start)
    return hit


def find_outliers(t, x):
    """Mask of the outliers of a signal sampled densely enough to follow its motion.

    A sample is an outlier when it departs from the motion, taken as the
    running median of the running median of the 2 OUTLIER_HALF_WIDTH + 1
    samples around it (bursts of up to OUTLIER_HALF_WIDTH outliers do not
    move it), by more than its noise allows: OUTLIER_SIGMAS standard
    deviations of the noise (:func:`phaseplane.analysis.noise_model.estimate_noise`
    of the samples left, at least the running median's typical nonzero
    step), the quantisation's bound, and OUTLIER_COURSE times what the
    motion itself moves over the window (a sample at a peak or a kink
    departs by up to that). Before the noise is estimated, the samples
    departing by ROUGH_SIGMAS times the departures' own scale (their lower
    quartile), or lying more than GROSS_FACTOR times the range of the
    central 98 % of the values from their median, are out: a record mostly
    made of outliers shows there.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times, s, strictly increasing.
    x : array_like, shape (N,)
        Finite samples.

    Returns
    -------
    numpy.ndarray of bool, shape (N,)
    """
    return _outliers(*_validate.record(t, min_samples=5, x=x))[0]


def _outliers(t, x):
    """(outlier mask, the noise of the samples left) of :func:`find_outliers`."""
    width = 2 * OUTLIER_HALF_WIDTH + 1
    if x.size < 2 * width:
        return np.zeros(x.size, dtype=bool), _estimate_noise(t, x)
    low, centre, high = np.percentile(x, [1.0, 50.0, 99.0])
    baseline = median_filter(median_filter(x, size=width, mode="nearest"), size=width, mode="nearest")
    course = maximum_filter(baseline, size=width, mode="nearest") - minimum_filter(baseline, size=width,
                                                                                  mode="nearest")
    departure = np.abs(x - baseline)
    steps = np.abs(np.diff(baseline))
    resolution = float(np.median(steps[steps > 0])) if np.any(steps > 0) else 0.0
    gross = np.abs(x - centre) > GROSS_FACTOR * (high - low if high > low else np.ptp(baseline))
    rough_scale = max(float(np.percentile(departure, 25)) / DEPARTURE_QUARTILE, resolution)
    outlier = gross | (departure > ROUGH_SIGMAS * rough_scale + OUTLIER_COURSE * course)
    if np.count_nonzero(~outlier) < 5:
        return outlier, _estimate_noise(t, x)
    noise = _estimate_noise(t[~outlier], x[~outlier])
    scale = max(noise.sigma, resolution)
    return outlier | (departure > OUTLIER_SIGMAS * scale + 2.0 * noise.bound + OUTLIER_COURSE * course), noise


def _times(t, where):
    """Up to LISTED times in words: "t = 1.5, 2.25 s and 3 more"."""
    listed = ", ".join(f"{float(t[i]):.6g}" for i in where[:LISTED])
    more = f" and {where.size - LISTED} more" if where.size > LISTED else ""
    return f"t = {listed} s{more}"


def _check_times(t):
    """ValueError, in one line, unless the time stamps strictly increase with steps and a span a clock gives."""
    span = float(t[-1] - t[0])
    mean_step = span / (t.size - 1)
    resolution = float(np.spacing(np.max(np.abs(t[[0, -1]]))))
    if np.isfinite(span) and resolution > CLOCK_DIGITS * abs(mean_step):
        raise ValueError(f"the time stamps near {np.max(np.abs(t)):.6g} s are rounded to {resolution:.3g} s, "
                         f"too coarse for their step of {mean_step:.3g} s: subtract the clock's origin")
    steps = np.diff(t)
    bad = np.flatnonzero(~(steps > 0))
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"the time stamps do not increase: sample {i + 1} (t = {float(t[i + 1])!r} s) follows "
                         f"t = {float(t[i])!r} s{f' ({bad.size} such steps in all)' if bad.size > 1 else ''}")
    step = float(np.median(steps))
    if not np.isfinite(span) or span > MAX_SPAN:
        raise ValueError(f"the record spans {span:.3g} s, more than {MAX_SPAN:g} s: are the times in seconds?")
    if step < MIN_STEP:
        raise ValueError(f"the typical time step is {step:.3g} s, below {MIN_STEP:g} s: are the times in seconds?")


def prepare_record(t, columns, min_samples=MIN_SAMPLES, may_be_constant=()):
    """A measured record checked, its damaged rows left out, its gaps found: what every reader starts from.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times, s.
    columns : dict of array_like, each shape (N,)
        The signals by name, e.g. ``{"M_w": ..., "alpha": ...}``.
    min_samples : int
        Samples needed after leaving out the damaged rows.
    may_be_constant : sequence of str
        Columns that may be constant (others must vary: a constant one is refused).

    Returns
    -------
    MeasuredRecord
        Its warnings name every sample left out (a value not finite, an
        outlier: :func:`find_outliers`), by column, with their count and
        times, and the gaps.

    Raises
    ------
    ValueError
        In one line, naming the problem: arrays of different lengths or not
        1-D; fewer than ``min_samples`` rows; time stamps that do not
        increase, steps below MIN_STEP, a span above MAX_SPAN or a clock
        rounded too coarsely for its step; a column with more than
        MAX_LEFT_OUT of its samples left out; a constant column not in
        ``may_be_constant``.
    """
    t = np.asarray(t, dtype=float)
    data = {name: np.asarray(x, dtype=float) for name, x in columns.items()}
    for name, x in {"t": t, **data}.items():
        if x.ndim != 1:
            raise ValueError(f"{name} must be 1-D, got shape {x.shape}")
        if x.size != t.size:
            raise ValueError(f"{name} has {x.size} samples but t has {t.size}")
    if t.size < min_samples:
        raise ValueError(f"the record has {t.size} samples; a reading needs at least {min_samples}")
    finite = {name: np.isfinite(x) for name, x in {"t": t, **data}.items()}
    rows = np.all(list(finite.values()), axis=0)
    if np.count_nonzero(rows) < min_samples:
        raise ValueError(f"the record has {np.count_nonzero(rows)} rows of finite values; a reading needs at "
                         f"least {min_samples}")
    _check_times(t[rows])
    lost, warnings = {}, []
    if not np.all(finite["t"]):
        where = np.flatnonzero(~finite["t"])
        warnings.append(f"t: {where.size} time stamp{'s' if where.size > 1 else ''} not finite, "
                        f"row{'s' if where.size > 1 else ''} left out (rows {', '.join(map(str, where[:LISTED]))}"
                        f"{f' and {where.size - LISTED} more' if where.size > LISTED else ''})")
    noise = {}
    for name, x in data.items():
        outlier = np.zeros(t.size, dtype=bool)
        outlier[rows], noise[name] = _outliers(t[rows], x[rows])
        lost[name] = ~finite[name] | outlier
        share = np.count_nonzero(lost[name] | ~finite["t"]) / t.size
        if share > MAX_LEFT_OUT:
            raise ValueError(f"{name}: {np.count_nonzero(lost[name])} of {t.size} samples ({100 * share:.0f} %) are "
                             f"not finite or are outliers, more than {100 * MAX_LEFT_OUT:.0f} %: the record is "
                             "mostly damage, not a measurement")
        for mask, what in ((~finite[name] & finite["t"], "not finite"), (outlier, "outlier")):
            where = np.flatnonzero(mask)
            if where.size:
                noun = "value" if what == "not finite" else "outlier"
                warnings.append(f"{name}: {where.size} {noun}{'s' if where.size > 1 else ''}"
                                f"{' not finite' if what == 'not finite' else ''} left out ({_times(t, where)})")
    keep = rows & ~np.any(list(lost.values()), axis=0)
    left_out = {name: t[mask & finite["t"]] for name, mask in lost.items() if np.any(mask)}
    t = t[keep]
    data = {name: x[keep] for name, x in data.items()}
    if t.size < min_samples:
        raise ValueError(f"the record has {t.size} usable samples; a reading needs at least {min_samples}")
    for name, x in data.items():
        if name not in may_be_constant and np.ptp(x) == 0:
            raise ValueError(f"{name} is constant ({x[0]:g}) over the whole record")
    gaps = find_gaps(t)
    if gaps:
        listed = "; ".join(f"{gap.length:.4g} s after t = {gap.start:.6g} s" for gap in gaps[:LISTED])
        more = f" and {len(gaps) - LISTED} more" if len(gaps) > LISTED else ""
        warnings.append(f"{len(gaps)} gap{'s' if len(gaps) > 1 else ''} in the time stamps ({listed}{more}): "
                        "the readings use the periods with data")
    return MeasuredRecord(t, data, gaps, left_out, noise, tuple(warnings))
