"""The model's angle for a record's moment: the simulator the identification fits.

The record's moment ``M_w(t)`` is applied to the model as the external
moment ``M_ext`` (built-in generator off, ``M_w0 = 0``), each sample held over
the step that follows it, the FMI 2.0 co-simulation rule, so that the answer
equals the FMU's through fmpy driven by the same samples.
"""

import numpy as np

from ..model.model import Pendulum

PARAMETER_NAMES = ("J", "mu", "k", "alpha_0", "M_TK0", "M_TS0")


def simulate_record(params, t, M, alpha_start=0.0, alpha_dot_start=0.0):
    """The model's angle at the record times, driven by the sampled moment.

    Parameters
    ----------
    params : dict
        J (kg.m2), mu (N.m.s/rad), k (N.m/rad), alpha_0 (rad), M_TK0 and
        M_TS0 (N.m); missing ones keep their Table 1 values.
    t : numpy.ndarray
        Sample times, s, strictly increasing.
    M : numpy.ndarray
        Moment M_w at the sample times, N.m; ``M[i]`` acts from ``t[i]`` to
        ``t[i+1]``.
    alpha_start, alpha_dot_start : float
        State at ``t[0]``, rad and rad/s.

    Returns
    -------
    numpy.ndarray
        alpha (rad) at every sample time.
    """
    pendulum = Pendulum()
    for name in PARAMETER_NAMES:
        if name in params:
            pendulum.set(name, params[name])
    pendulum.set("M_w0", 0.0)
    pendulum.set("alpha_start", alpha_start)
    pendulum.set("alpha_dot_start", alpha_dot_start)
    pendulum.set("M_ext", M[0])
    pendulum.initialize(t[0])
    alpha = np.empty(t.size)
    alpha[0] = pendulum.get("alpha")
    times, moments = t.tolist(), M.tolist()
    for i in range(1, t.size):
        pendulum.set("M_ext", moments[i - 1])
        pendulum.do_step(times[i - 1], times[i] - times[i - 1])
        alpha[i] = pendulum.get("alpha")
    return alpha
