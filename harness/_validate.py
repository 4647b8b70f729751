"""The package's input checks: one function per kind of value, one way of saying what is wrong.

A public function checks what its caller gave, once, with these; the private
helpers it calls take the checked values. A refused scalar reads
``"<name> = <value> is not allowed: it must be <what is allowed>"`` (the
model's own refusals read the same); a refused array names its problem
(shape, length, non-finite samples). Every check raises ``ValueError``.

The scalar checks use the standard library only, so that the settings the
command line shows can be checked without importing numpy; the array checks
import it when first called.
"""

import math
import numbers

# Rounding slack, in forcing periods, when times are counted in periods: a record
# of exactly n periods (up to rounding of t) then counts n whole periods and keeps
# its first sample, and a stroboscopic instant on the last sample is kept.
PERIOD_SLACK = 1e-9


def require(ok, name, allowed, value):
    """ValueError ``"<name> = <value> is not allowed: it must be <allowed>"`` unless ``ok``."""
    if not ok:
        raise ValueError(f"{name} = {value!r} is not allowed: it must be {allowed}")


def is_int(value):
    """Whether ``value`` is an integer proper (an int or numpy integer; not a bool, not an integral float)."""
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def number(value, name):
    """Return ``value``, requiring a real number (int or float; not a bool, not a string such as "100").

    Its range (NaN, sign) is left to the caller's own check: the model's
    parameters, for one, say which values each allows.
    """
    value = _scalar(value)
    require(_is_real(value), name, "a number" + (", not a string" if isinstance(value, str) else ""), value)
    return value


def finite(value, name):
    """Return ``value`` as a finite float."""
    return _real(value, name, "a finite number", lambda v: True)


def positive(value, name):
    """Return ``value`` as a float, requiring it finite and > 0."""
    return _real(value, name, "a finite number > 0", lambda v: v > 0)


def nonnegative(value, name):
    """Return ``value`` as a float, requiring it finite and >= 0."""
    return _real(value, name, "a finite number >= 0", lambda v: v >= 0)


def count(value, name, minimum=1):
    """Return ``value`` as an int >= ``minimum`` (bools, integral floats and strings refused)."""
    value = _scalar(value)
    require(is_int(value) and value >= minimum, name, f"an integer >= {minimum}", value)
    return int(value)


def _real(value, name, allowed, within):
    """``value`` as a float if it is a finite real number ``within`` allows; else ValueError."""
    value = _scalar(value)
    real = _is_real(value)
    require(real and math.isfinite(value) and within(value), name, allowed, float(value) if real else value)
    return float(value)


def _is_real(value):
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _scalar(value):
    """A numpy scalar or 0-d array as the Python number it holds; anything else unchanged."""
    if getattr(value, "ndim", None) == 0 and hasattr(value, "item"):
        return value.item()
    return value


def signal(x, name, min_samples=1):
    """Return `x` as a finite 1-D float array with at least `min_samples` samples."""
    import numpy as np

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
    import numpy as np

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
    if out[0].size < min_samples:
        raise ValueError(f"{names[0]} needs at least {min_samples} samples, got {out[0].size}")
    return out


def points(p, name="points", min_points=1, dims=2):
    """Return `p` as a finite float array of shape (N, dims), N >= `min_points` (dims None: any D >= 1)."""
    import numpy as np

    a = np.asarray(p, dtype=float)
    if a.ndim != 2 or a.shape[1] < 1 or (dims is not None and a.shape[1] != dims):
        raise ValueError(f"{name} must have shape (N, {'D' if dims is None else dims}), got {a.shape}")
    if a.shape[0] < min_points:
        raise ValueError(f"{name} needs at least {min_points} points, got {a.shape[0]}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains non-finite values (NaN or inf)")
    return a
