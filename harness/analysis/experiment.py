"""Readings of one simulated experiment against the model it came from.

A forced record is read by :func:`phaseplane.analysis.readings.analyze` and
set beside the linear model's answer (eq. 17, the eq.-13 ellipse); a free one
by where it comes to rest; both by the energy balance of the FMU's energy
outputs (input work = stored + dissipated, at every instant: fmu_src/README.md, Known answers).
"""

import numpy as np

from .harmonics import first_harmonic
from .linear_model import linear_response
from .lissajous import ellipse_area, ellipse_eq13_residual, lissajous
from .readings import analyze


def forced_readings(record, parameters, omega=None, t_transient=None, noise_sigma=None):
    """Readings of a forced record: :func:`phaseplane.analysis.readings.analyze`, the linear model, the energy balance.

    Parameters
    ----------
    record : dict of numpy.ndarray
        ``time``, ``M_w``, ``alpha`` and the FMU's ``E_*`` outputs (and
        ``alpha_dot``, used for the map's points when present).
    parameters : dict
        FMU start values (J, mu, k of the linear model).
    omega : float, optional
        Forcing angular frequency, rad/s (default: found in M_w by analyze).
    t_transient : float, optional
        Start of the steady part, s (default: found by analyze).
    noise_sigma : float, optional
        Measurement noise on alpha, rad (0: exact; default: estimated).

    Returns
    -------
    dict
        ``noise_sigma`` (as given); ``readings`` (analyze's JSON, with the
        omega and t_transient used); ``linear_model`` {``forcing_amplitude``
        N.m (first harmonic of M_w), ``amplitude`` rad, ``phase`` rad,
        ``loop_area`` J}; ``ellipse_eq13_residual_rms``, the RMS of the eq.-13
        residual of the steady Lissajous points against the linear model's
        ellipse (0 for a linear response, large where freeplay and friction
        deform it; a thin ellipse, small lag, makes it sensitive to noise);
        ``energy_residual``.
    """
    t, M_w, alpha = record["time"], record["M_w"], record["alpha"]
    readings = analyze(t, M_w, alpha, omega, t_transient=t_transient, noise_sigma=noise_sigma,
                       alpha_dot=record.get("alpha_dot"))
    omega, t_transient = readings["omega"], readings["t_transient"]
    A = first_harmonic(t, M_w, omega, t_transient)[0]
    gain, lag = linear_response(omega, parameters["J"], parameters["mu"], parameters["k"])
    B = abs(A) * gain
    residual = ellipse_eq13_residual(*lissajous(t, M_w, alpha, omega, t_transient), A, B, lag)
    return {
        "noise_sigma": noise_sigma,
        "readings": readings,
        "linear_model": {"forcing_amplitude": A, "amplitude": B,
                         "phase": lag, "loop_area": ellipse_area(A, B, lag)},
        "ellipse_eq13_residual_rms": float(np.sqrt(np.mean(residual**2))),
        "energy_residual": energy_residual(record),
    }


def free_readings(record, parameters):
    """Where a free motion ends, against its resting band, and the energy balance residual.

    The resting band |alpha| <= alpha_0 + M_TS0/k is where the spring moment
    cannot overcome static friction (fmu_src/README.md, Known answers).

    Returns
    -------
    dict
        ``rest`` {``alpha_end`` rad, ``stuck_end``, ``t_stop`` (s, start of
        the final stuck phase, or None), ``resting_band`` rad,
        ``inside_band``}; ``energy_residual``.
    """
    stuck = np.asarray(record["stuck"], dtype=bool)
    moving = np.flatnonzero(~stuck)
    t_stop = None
    if stuck[-1]:
        t_stop = float(record["time"][moving[-1] + 1] if moving.size else record["time"][0])
    band = parameters["alpha_0"] + parameters["M_TS0"] / parameters["k"]
    alpha_end = float(record["alpha"][-1])
    rest = {"alpha_end": alpha_end, "stuck_end": bool(stuck[-1]), "t_stop": t_stop,
            "resting_band": band, "inside_band": abs(alpha_end) <= band}
    return {"rest": rest, "energy_residual": energy_residual(record)}


def energy_residual(record):
    """Largest relative residual of the energy balance over a record.

    ``E_input - (E_kinetic + E_spring - their start values) - E_viscous - E_friction``
    divided by the largest energy that flowed, from the FMU's energy outputs.
    """
    stored = record["E_kinetic"] + record["E_spring"]
    residual = record["E_input"] - (stored - stored[0]) - record["E_viscous"] - record["E_friction"]
    scale = max(np.max(np.abs(record[k])) for k in ("E_input", "E_viscous", "E_friction", "E_kinetic", "E_spring"))
    return float(np.max(np.abs(residual)) / scale) if scale > 0 else 0.0
