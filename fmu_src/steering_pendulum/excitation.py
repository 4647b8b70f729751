"""The input generator of the paper's block diagram.

``M_gen(t) = luz(M_w0*sin(omega*t + phi), luz_gen)``. Between its switching
instants (where ``|M_w0*sin| = luz_gen``) the generator is
``A*sin(omega*t + phi) + C`` with constant ``A`` and ``C``: a *piece*. The
exact solver treats each switching instant as an event, so the generator is
followed exactly inside a communication step. Plain functions on floats, like
the rest of the solver (see ``exact.py``).
"""

import math

from .luz_tar import luz

_TWO_PI = 2.0 * math.pi


def generator(t, M_w0, omega, phi, luz_gen):
    """M_gen(t) in N.m."""
    return luz(M_w0 * math.sin(omega * t + phi), luz_gen)


def piece(t, M_w0, omega, phi, luz_gen):
    """The generator piece that starts at time ``t``.

    Returns
    -------
    A, C : float
        ``M_gen = A*sin(omega*t + phi) + C`` (N.m) until ``t_next``.
    t_next : float
        The next switching instant after ``t`` in s (``math.inf`` if none).
    """
    if omega == 0.0:
        return 0.0, generator(t, M_w0, omega, phi, luz_gen), math.inf
    if luz_gen == 0.0:
        return M_w0, 0.0, math.inf
    if luz_gen >= abs(M_w0):
        return 0.0, 0.0, math.inf
    theta = omega * t + phi
    u = theta % _TWO_PI
    c = math.asin(luz_gen / abs(M_w0))
    # Ahead by a few ulps of theta: an anchor placed on a switching instant by
    # rounding sits just before it and must not find it again.
    ahead = u + 64.0 * 2.2e-16 * max(1.0, abs(theta))
    nxt = _TWO_PI + c
    for b in (_TWO_PI - c, math.pi + c, math.pi - c, c):  # the first switching phase ahead
        if b > ahead:
            nxt = b
    t_next = t + (nxt - u) / omega
    middle = M_w0 * math.sin(theta + 0.5 * (nxt - u))
    if middle > luz_gen:
        return M_w0, -luz_gen, t_next
    if middle < -luz_gen:
        return M_w0, luz_gen, t_next
    return 0.0, 0.0, t_next
