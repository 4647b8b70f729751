"""The moment between a record's samples: what the fits drive the model with.

A rig measures a continuous moment M_w(t) and samples it; a fit that holds
each sample over the following step (the FMI 2.0 co-simulation rule) is
wrong by about M_w' h / 2 over every step, which on a fast or near-resonant
system (omega h of a few hundredths) is worth thousands of noise units of
chi-squared at the true parameters, and a fit puts it into friction or
freeplay. The input model follows the record instead:

- ``lines``: the moment is a sum of at most MAX_LINES periodic lines (a
  fundamental and its harmonics each: a sine, a distorted sine, two
  incommensurate sines), their frequencies and coefficients fitted by least
  squares, kept when it explains the column down to its noise
  (:func:`phaseplane.analysis.noise_model.estimate_noise`). It averages a
  noisy moment column (1-5 % noise would otherwise drive the model with
  noise), and it is known inside a gap of the record, so the simulation
  runs on through it;
- ``spline``: a clean column that no such sum explains: the cubic spline
  through the samples (not-a-knot);
- ``smoothing``: a noisy column that no such sum explains: the cubic spline
  through the samples smoothed by a local polynomial fit, its window set by
  the package's one smoothing rule
  (:func:`phaseplane.analysis.sampling.smoothing_window`, for the column's
  noise and a motion at the carrier frequency below);
- ``held``: each sample held over the following step, where the record says
  so (a record of an FMU run: ``held=True``).

Between two samples the curve is passed to the model's exact solver as one
piece ``A sin(omega t + phi) + C`` per step (:func:`phaseplane.model.exact.run_pieces`):
``omega`` one carrier frequency for the whole record (the moment's strongest
line, kept within CARRIER_STEP of the step), and ``A, phi, C`` matched to the
curve's values at both ends of the step and to its integral over it. The
moment is then continuous, its impulse over every step is the curve's, and
a sampled sine at the carrier frequency is reproduced exactly; what is left
is the curve's cubic term beyond the piece's, of order (omega h)**3 / 100 of
the moment.
"""

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import interpolate, signal

from ..analysis.harmonics import fourier_design
from ..analysis.noise_model import NoiseModel, estimate_noise
from ..analysis.sampling import smoothing_window

KINDS = ("lines", "spline", "smoothing", "held")
# Periodic lines at most in the ``lines`` model, harmonics per line at most.
MAX_LINES, MAX_HARMONICS = 3, 10
# The carrier's phase advance over a typical step: omega*h within these bounds. Below, the piece's
# sine and constant nearly cancel (the 3 x 3 match loses digits as 1/(omega h)**2); above, it leaves
# the steps' curvature to the sine alone.
CARRIER_STEP = (0.05, 1.0)
# A step of less than this carrier phase gets its mean moment, held (its cubic term is nil).
TINY_STEP = 1e-3
# The lines model explains the column when its residual variance (per degree of freedom) is within
# the noise's, allowing for the noise estimate's error (this many of its standard errors) and the
# residual's own scatter (this many of sqrt(2/N)).
LINES_MARGIN = 3.0
# A clean column is explained to this share of its spread (rounding of the samples, of the fit).
# The least share of the grid of the step that the samples may fill for their spectrum to be read on it.
GRID_SHARE = 0.25
CLEAN_SHARE = 1e-9


@dataclass(frozen=True)
class InputModel:
    """The moment of a record, as the solver takes it: one piece per step.

    Attributes
    ----------
    kind : str
        One of KINDS.
    omega : float
        Carrier angular frequency of every piece, rad/s.
    times : numpy.ndarray
        The simulation's times, s: the record's samples, and where the model
        spans a gap, samples at the typical step inside it.
    amplitudes, phases, offsets : numpy.ndarray
        Per step from ``times[i]`` to ``times[i + 1]``: the moment is
        ``amplitudes[i] * sin(omega * t + phases[i]) + offsets[i]``, N.m, rad, N.m.
    observed : numpy.ndarray of int
        Index into ``times`` of each record sample.
    moment : numpy.ndarray
        The model's moment at the record's samples, N.m.
    noise : NoiseModel
        The noise of the moment column.
    lines : tuple of float
        The fundamentals of the lines model (rad/s); empty for the others.
    """

    kind: str
    omega: float
    times: np.ndarray = field(repr=False)
    amplitudes: np.ndarray = field(repr=False)
    phases: np.ndarray = field(repr=False)
    offsets: np.ndarray = field(repr=False)
    observed: np.ndarray = field(repr=False)
    moment: np.ndarray = field(repr=False)
    noise: NoiseModel
    lines: tuple = ()

    @property
    def spans_gaps(self):
        """Whether the model knows the moment inside the record's gaps (the simulation runs through them)."""
        return self.kind in ("lines", "held")

    def head(self, samples):
        """The model of the record's first ``samples`` samples."""
        end = int(self.observed[samples - 1]) + 1
        return InputModel(self.kind, self.omega, self.times[:end], self.amplitudes[:end], self.phases[:end],
                          self.offsets[:end], self.observed[:samples], self.moment[:samples], self.noise,
                          self.lines)

    def describe(self):
        """JSON-able: ``kind``, ``carrier_omega`` (rad/s), ``lines`` (rad/s), ``moment_noise`` (the column's noise)."""
        return {"kind": self.kind, "carrier_omega": float(self.omega), "lines": [float(w) for w in self.lines],
                "moment_noise": self.noise.as_dict()}


def input_model(t, M, held=False, gaps=(), noise=None):
    """The input model of a record's moment column (see the module docstring).

    Parameters
    ----------
    t, M : numpy.ndarray
        Sample times (s, strictly increasing) and the moment column (N.m), finite.
    held : bool
        Each sample held over the following step (a record of an FMU run).
    gaps : sequence of phaseplane.analysis.artefacts.Gap
        Rows missing: a model that knows the moment there puts samples inside them.
    noise : NoiseModel, optional
        The column's noise (default: estimated from it).

    Returns
    -------
    InputModel
    """
    t, M = np.asarray(t, dtype=float), np.asarray(M, dtype=float)
    noise = estimate_noise(t, M) if noise is None else noise
    if held:
        zeros = np.zeros(t.size)
        return InputModel("held", 1.0, t, zeros, zeros, M.copy(), np.arange(t.size), M.copy(), noise)
    lines = _lines_fit(t, M, noise)
    if lines is not None:
        omegas, coef, harmonics = lines
        times, observed = _with_gap_samples(t, gaps)
        curve = _LinesCurve(0.5 * (t[0] + t[-1]), omegas, harmonics, coef)
        kind, carrier = "lines", omegas[0]
    else:
        times, observed = t, np.arange(t.size)
        carrier = dominant_frequency_share(t, M)[1]
        if noise.kind == "none":
            curve, kind = _SplineCurve(interpolate.CubicSpline(t, M)), "spline"
        else:
            curve, kind = _SplineCurve(interpolate.CubicSpline(t, _smoothed(t, M, noise, carrier))), "smoothing"
        omegas = ()
    h = float(np.median(np.diff(t)))
    carrier = min(max(carrier, CARRIER_STEP[0] / h), CARRIER_STEP[1] / h)
    values = curve.value(times)
    amplitudes, phases, offsets = _pieces(times, values, curve.integral(times), carrier)
    moment = M.copy() if kind == "spline" else values[observed]
    return InputModel(kind, carrier, times, amplitudes, phases, offsets, observed, moment, noise,
                      tuple(float(w) for w in omegas))


def _smoothed(t, M, noise, omega):
    """M smoothed by a cubic Savitzky-Golay fit over the window of the package's rule (the samples taken as even)."""
    dt = float(np.median(np.diff(t)))
    scale_time = 1.0 / omega if omega > 0.0 else (t[-1] - t[0]) / 10.0
    window = smoothing_window(noise, dt, scale_time, 0.5 * float(np.ptp(M)), derivative=0, degree=3)
    window = min(window, M.size - (1 - M.size % 2))
    return signal.savgol_filter(M, window, min(3, window - 1)) if window > 3 else M


def dominant_frequency_share(t, M):
    """Share of the input's power (its mean removed) within 3 bins of its strongest line, and that line (rad/s).

    The samples are placed on the grid of the typical step, the rows a gap
    leaves out at 0: the spectrum of the samples as if evenly spaced puts
    every line where the missing share of the rows moves it (a sine with a
    third of its rows missing read 2/3 of its frequency).
    """
    dt = float(np.median(np.diff(t)))
    m = _on_grid(t, M - M.mean(), dt)
    power = np.abs(np.fft.rfft(m * np.hanning(m.size))) ** 2
    total = float(power.sum())
    if total == 0.0:
        return 0.0, 0.0
    peak = int(np.argmax(power))
    share = float(power[max(peak - 3, 0):peak + 4].sum()) / total
    return share, 2.0 * math.pi * peak / (m.size * dt)


def _on_grid(t, x, dt):
    """``x`` at the nearest points of the grid t[0] + i*dt, 0 where no sample falls; x itself where none is
    missing, or where the gaps are most of the span (GRID_SHARE): the spectrum of a grid mostly empty says no
    more than the samples' own, and a gap of a day at 1 ms would make it of 1e8 points."""
    index = np.rint((t - t[0]) / dt).astype(np.int64)
    if index[-1] + 1 == t.size or index[-1] + 1 > t.size / GRID_SHARE:
        return x
    grid = np.zeros(int(index[-1]) + 1)
    grid[index] = x
    return grid


# --- the lines model ------------------------------------------------------------------

def _harmonics(omegas, nyquist):
    return [max(1, min(MAX_HARMONICS, int(nyquist / w))) for w in omegas]


def _lines_design(tau, omegas, harmonics):
    """Columns 1, then sin and cos of each line's harmonics: shape (N, 1 + 2 sum(harmonics))."""
    return np.column_stack([np.ones(tau.size)] + [fourier_design(tau, w, n)[:, 1:] for w, n in zip(omegas, harmonics)])


def _lines_fit(t, M, noise):
    """(fundamentals, coefficients, harmonics) of M as a sum of periodic lines within its noise; None if none does.

    Lines are added one at a time at the strongest line of what the others
    leave (the FFT peak), all fundamentals then refined together by least
    squares with the coefficients projected out, each within 1.5 Rayleigh
    bins of its peak.
    """
    spread = float(np.std(M))
    if spread == 0.0 or t.size < 8:
        return None
    tau = t - 0.5 * (t[0] + t[-1])
    nyquist = math.pi / float(np.median(np.diff(t)))
    bin_width = 2.0 * math.pi / (t[-1] - t[0])
    allowed = max(noise.sigma, CLEAN_SHARE * spread) ** 2 * (
        1.0 + LINES_MARGIN * (noise.variance_error + math.sqrt(2.0 / t.size)))
    residual, omegas = M - M.mean(), []
    for _ in range(MAX_LINES):
        line = dominant_frequency_share(t, residual)[1]
        if not bin_width <= line < nyquist:
            return None
        omegas = _refine(tau, M, [*omegas, line], nyquist, bin_width)
        harmonics = _harmonics(omegas, nyquist)
        design = _lines_design(tau, omegas, harmonics)
        coef = _solve(design, M)
        residual = M - design @ coef
        dof = t.size - design.shape[1] - len(omegas)
        if dof > 0 and float(residual @ residual) / dof <= allowed:
            return omegas, coef, harmonics
    return None


def _solve(design, y):
    """Least-squares coefficients of y on the design's columns, by the (small) normal equations."""
    return np.linalg.lstsq(design.T @ design, design.T @ y, rcond=None)[0]


def _refine(tau, M, omegas, nyquist, bin_width, iterations=30):
    """The fundamentals refined together: Gauss-Newton with the coefficients projected out (variable
    projection), each step within a bin, each fundamental within 1.5 bins of where it started."""
    start = np.array(omegas, dtype=float)
    w = start.copy()
    harmonics = _harmonics(start, nyquist)
    for _ in range(iterations):
        design = _lines_design(tau, w, harmonics)
        coef = _solve(design, M)
        residual = M - design @ coef
        slopes, column = [], 1
        for omega, n in zip(w, harmonics):  # d(model)/d(omega) of each line
            k = np.arange(1, n + 1)
            sin, cos = design[:, column:column + n], design[:, column + n:column + 2 * n]
            a, b = coef[column:column + n], coef[column + n:column + 2 * n]
            slopes.append(tau * (cos @ (k * a) - sin @ (k * b)))
            column += 2 * n
        slopes = np.column_stack(slopes)
        slopes = slopes - design @ _solve(design, slopes)
        step = np.linalg.lstsq(slopes, residual, rcond=None)[0]
        w = np.clip(w + np.clip(step, -bin_width, bin_width), start - 1.5 * bin_width, start + 1.5 * bin_width)
        if np.all(np.abs(step) <= 1e-13 * w):
            break
    return [float(x) for x in w]


@dataclass(frozen=True)
class _LinesCurve:
    """The lines model's moment: value and integrals over steps, in closed form."""

    t_mid: float
    omegas: list
    harmonics: list
    coef: np.ndarray

    def value(self, times):
        return _lines_design(times - self.t_mid, self.omegas, self.harmonics) @ self.coef

    def integral(self, times):
        """Integral over each step [times[i], times[i+1]] (N.m.s): each column's at the step's middle, exactly."""
        h = np.diff(times)
        middle = 0.5 * (times[1:] + times[:-1]) - self.t_mid
        columns = [h]
        for w, n in zip(self.omegas, self.harmonics):
            k = w * np.arange(1, n + 1)
            factor = 2.0 * np.sin(np.outer(h, k) / 2.0) / k  # int of sin(k w (m + s)), |s| < h/2, over sin(k w m)
            design = fourier_design(middle, w, n)
            columns += [design[:, 1:n + 1] * factor, design[:, n + 1:] * factor]
        return np.column_stack(columns) @ self.coef


@dataclass(frozen=True)
class _SplineCurve:
    """A scipy spline's values and integrals over steps."""

    spline: object

    def value(self, times):
        return self.spline(times)

    def integral(self, times):
        primitive = self.spline.antiderivative()(times)
        return np.diff(primitive)


def _with_gap_samples(t, gaps):
    """(times with samples at the typical step inside each gap, index of each record sample in them)."""
    if not gaps:
        return t, np.arange(t.size)
    h = float(np.median(np.diff(t)))
    inside = [np.linspace(g.start, g.start + g.length, max(int(math.ceil(g.length / h)), 1) + 1)[1:-1] for g in gaps]
    times = np.concatenate([t, *inside])
    order = np.argsort(times, kind="stable")
    times = times[order]
    observed = np.flatnonzero(order < t.size)
    return times, observed


# --- the pieces -------------------------------------------------------------------------

def _pieces(times, values, integrals, omega):
    """Per step, A sin(omega t + phi) + C with the curve's values at both ends and its integral over the step.

    In the step's own time s in [0, h]: C + a sin(omega s) + b cos(omega s),
    three linear conditions solved in closed form; then A = hypot(a, b),
    phi = atan2(b, a) - omega t_i. A step shorter than TINY_STEP / omega
    gets its mean moment, held.
    """
    h = np.diff(times)
    x = omega * h
    s = np.sin(x)
    one_minus_c = 2.0 * np.sin(0.5 * x) ** 2
    D = values[1:] - values[:-1]
    E = integrals - values[:-1] * h
    det = (2.0 * one_minus_c / omega - s * h)
    tiny = x < TINY_STEP
    det = np.where(tiny, 1.0, det)
    a = ((s / omega - h) * D + one_minus_c * E) / det
    b = (s * E - one_minus_c / omega * D) / det
    a, b = np.where(tiny, 0.0, a), np.where(tiny, 0.0, b)
    offsets = np.where(tiny, integrals / h, values[:-1] - b)
    amplitudes = np.hypot(a, b)
    phases = np.remainder(np.arctan2(b, a) - omega * times[:-1], 2.0 * math.pi)
    pad = [0.0]
    return np.concatenate([amplitudes, pad]), np.concatenate([phases, pad]), np.concatenate([offsets, pad])
