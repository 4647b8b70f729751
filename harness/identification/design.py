"""Test inputs for identification: records that let every parameter leave its mark."""

import numpy as np


def design_input(duration, step, seed=0, levels=(1.0, 0.3, 2.0, 0.6, 1.5, 0.4), omega_0=14.142):
    """A rich test input: a multi-sine under an amplitude staircase.

    Eight sines, log-spaced from 0.25*omega_0 to 3*omega_0 with seeded random
    phases, normalised to unit peak, plus a slow sine at 0.07*omega_0 of half
    that weight; the sum is scaled by amplitude levels held for equal parts
    of the record. Low levels make the wheel stick (and stay inside the
    freeplay), high ones make it cross the freeplay edges and slip through
    the resonance, so that every parameter leaves its mark.

    Parameters
    ----------
    duration, step : float
        Record length and sample time, s.
    seed : int
        Seed of the numpy Generator that draws the phases.
    levels : sequence of float
        Peak moments of the successive parts, N.m.
    omega_0 : float
        Natural angular frequency the design is centred on, rad/s.

    Returns
    -------
    t, M : numpy.ndarray
        Sample times (s) and moment (N.m).
    """
    n = round(duration / step)
    t = step * np.arange(n + 1)
    rng = np.random.default_rng(seed)
    omegas = omega_0 * np.geomspace(0.25, 3.0, 8)
    phases = rng.uniform(0.0, 2.0 * np.pi, omegas.size)
    wave = np.sin(np.outer(t, omegas) + phases).sum(axis=1)
    wave = wave / np.max(np.abs(wave)) + 0.5 * np.sin(0.07 * omega_0 * t)
    envelope = np.asarray(levels, dtype=float)[np.minimum((t / duration * len(levels)).astype(int),
                                                          len(levels) - 1)]
    return t, envelope * wave / 1.5
