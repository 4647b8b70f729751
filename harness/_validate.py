"""Input checks shared by the harness analyses.

Every check raises ``ValueError`` with a message naming the offending argument, so
that a bad measured record fails loudly instead of producing a silent NaN.
"""

import numpy as np

# Rounding slack, in forcing periods, when times are counted in periods: a record
# of exactly n periods (up to rounding of t) then counts n whole periods and keeps
# its first sample, and a stroboscopic instant on the last sample is kept.
PERIOD_SLACK = 1e-9


def signal(x, name, min_samples=1):
    """Return `x` as a finite 1-D float array with at least `min_samples` samples."""
    a = np.asarray(x, dtype=float)
    if a.ndim != 1:
        raise ValueError(f"{name} must be 1-D, got shape {a.shape}")
    if a.size < min_samples:
        raise ValueError(f"{name} needs at least {min_samples} samples, got {a.size}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains non-finite values (NaN or inf)")
    return a


def record(t, min_samples=3, **signals):
    """Check a time record: `t` strictly increasing, every signal finite and as long as `t`.

    Returns ``[t, *signals]`` as float arrays, signals in keyword order.
    """
    out = same_length(min_samples, t=t, **signals)
    if np.any(np.diff(out[0]) <= 0):
        raise ValueError("t must be strictly increasing")
    return out


def same_length(min_samples=1, **signals):
    """Check finite 1-D signals of one common length; returns them in keyword order."""
    out = [signal(x, name) for name, x in signals.items()]
    names = list(signals)
    for name, x in zip(names[1:], out[1:]):
        if x.size != out[0].size:
            raise ValueError(f"{name} has {x.size} samples but {names[0]} has {out[0].size}")
    signal(out[0], names[0], min_samples)
    return out


def points(p, name="points", min_points=1):
    """Return `p` as a finite float array of shape (N, 2), N >= `min_points`."""
    a = np.asarray(p, dtype=float)
    if a.ndim != 2 or a.shape[1] != 2:
        raise ValueError(f"{name} must have shape (N, 2), got {a.shape}")
    if a.shape[0] < min_points:
        raise ValueError(f"{name} needs at least {min_points} points, got {a.shape[0]}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains non-finite values (NaN or inf)")
    return a


def positive(value, name):
    """Return `value` as a float, requiring it finite and > 0."""
    v = finite(value, name)
    if v <= 0:
        raise ValueError(f"{name} must be positive, got {value!r}")
    return v


def nonnegative(value, name):
    """Return `value` as a float, requiring it finite and >= 0."""
    v = finite(value, name)
    if v < 0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return v


def finite(value, name):
    """Return `value` as a finite float scalar."""
    v = np.asarray(value, dtype=float)
    if v.ndim != 0 or not np.isfinite(v):
        raise ValueError(f"{name} must be a finite scalar, got {value!r}")
    return float(v)


def count(value, name, minimum=1):
    """Return `value` as an int >= `minimum` (bools and non-integral numbers rejected)."""
    if isinstance(value, bool) or int(value) != value or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)

