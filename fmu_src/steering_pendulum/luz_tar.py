"""The paper's two nonsmooth characteristics (Fig. 6): luz and tar.

``luz`` (Polish for "play") is the dead zone of the freeplay: the spring
moment is ``k*luz(alpha, alpha_0)``. ``tar`` (Polish for "friction") is its
inverse, the viscous + Coulomb characteristic: the slipping friction moment is
``mu*tar(alpha_dot, M_TK0/mu)``. The model writes it as
``mu*alpha_dot + M_TK0*sgn(alpha_dot)`` so that mu = 0 works.
"""


def luz(x, a):
    """Dead zone of half-width ``a >= 0``: 0 inside ``[-a, a]``, shifted line outside."""
    if x > a:
        return x - a
    if x < -a:
        return x + a
    return 0.0


def sgn(x):
    """Sign as -1.0, 0.0 or 1.0."""
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


def tar(v, a):
    """Inverse dead zone ``v + a*sgn(v)`` for ``v != 0``.

    At ``v == 0`` the characteristic is the whole segment ``[-a, a]``; this
    function returns 0 there, and the stuck mode of the model decides the
    value actually taken (the holding moment).
    """
    return v + a * sgn(v)
