"""Closed-form solution of one mode of the pendulum between two events.

Between events every mode of eq. (14) is the linear ODE with constant
coefficients

    J*y'' + mu*y' + K*y = C + A*sin(omega*tau + theta),   y(0) = y0, y'(0) = v0,

with ``tau`` the time since the segment's anchor. ``K`` is k outside the
dead zone and 0 inside it; ``C`` collects the external constant moments and
the kinetic friction ``-s*M_TK0``. The solution is particular + homogeneous,
written so that it stays accurate in every case the physics allows:
under-, critically and over-damped, ``K = 0`` and ``mu = 0`` (alone or
together), and undamped resonance ``K = J*omega**2``.
"""

import math

# Gauss-Legendre 8-point rule on [0, 1]: exact for degree 15, so on a cell of
# 1.2/rate it integrates products of the solution's modes to rounding.
_GL_NODES = (0.019855071751231912, 0.10166676129318664, 0.2372337950418355, 0.4082826787521751,
             0.5917173212478248, 0.7627662049581645, 0.8983332387068134, 0.9801449282487681)
_GL_WEIGHTS = (0.05061426814518853, 0.11119051722668721, 0.15685332293894344, 0.18134189168918083,
               0.18134189168918083, 0.15685332293894344, 0.11119051722668721, 0.05061426814518853)


class LinearSegment:
    """The solution ``y(tau), y'(tau)`` of the ODE above.

    Parameters
    ----------
    J : float
        Moment of inertia, kg.m2 (> 0).
    mu : float
        Viscous damping, N.m.s/rad (>= 0).
    K : float
        Stiffness acting in this segment, N.m/rad (>= 0).
    C, A : float
        Constant and sinusoidal parts of the moment, N.m.
    omega : float
        Angular frequency of the sinusoidal part, rad/s (>= 0).
    theta : float
        Phase of the sinusoidal part at ``tau = 0``, rad.
    y0, v0 : float
        Initial value (rad) and rate (rad/s).
    """

    def __init__(self, J, mu, K, C, A, omega, theta, y0, v0):
        if A == 0.0 or omega == 0.0:
            C, A = C + A * math.sin(theta), 0.0
        self.J, self.mu, self.K, self.C, self.A = J, mu, K, C, A
        self.omega, self.theta = omega, theta
        self._init_particular()
        yp0, vp0 = self._particular(0.0)[:2]
        self._init_homogeneous(y0 - yp0, v0 - vp0)
        self.rate = max(self._natural_rate, omega if A else 0.0)
        self._cells = [(0.0, 0.0)]  # prefix integrals at multiples of cell

    # --- particular solution -------------------------------------------------

    def _init_particular(self):
        J, mu, K, A, w = self.J, self.mu, self.K, self.A, self.omega
        d = K - J * w * w
        den = d * d + (mu * w) ** 2
        self._resonant = A != 0.0 and den == 0.0
        if self._resonant:      # mu = 0, K = J*omega^2: secular -A/(2 J w) tau cos
            self._P, self._Q = 0.0, A / (2.0 * J * w)
        elif A != 0.0:
            self._P, self._Q = A * d / den, -A * mu * w / den
        else:
            self._P = self._Q = 0.0

    def _particular(self, tau):
        """(y_p, y_p', sin(theta(tau))) of the particular solution."""
        C, J, mu, K = self.C, self.J, self.mu, self.K
        if K > 0.0:
            y, v = C / K, 0.0
        elif mu > 0.0:
            y, v = C / mu * tau, C / mu
        else:
            y, v = 0.5 * C / J * tau * tau, C / J * tau
        if self.A == 0.0:
            return y, v, 0.0
        w = self.omega
        s, c = math.sin(w * tau + self.theta), math.cos(w * tau + self.theta)
        if self._resonant:
            q = self._Q
            return y - q * tau * c, v - q * c + q * w * tau * s, s
        P, Q = self._P, self._Q
        return y + P * s + Q * c, v + w * (P * c - Q * s), s

    # --- homogeneous solution ------------------------------------------------

    def _init_homogeneous(self, h0, vh0):
        J, mu, K = self.J, self.mu, self.K
        sigma = -0.5 * mu / J
        disc = mu * mu - 4.0 * J * K
        self._sigma, self._h0, self._h1 = sigma, h0, vh0 - sigma * h0
        self._under = disc < 0.0
        self._beta = math.sqrt(abs(disc)) / (2.0 * J)
        self._natural_rate = math.sqrt(K / J) if self._under else -sigma + self._beta

    def _homogeneous(self, tau):
        """(y_h, y_h'): e^(sigma tau) (h0 c(tau) + h1 s(tau)) with c, s the
        cos/sin (under-damped) or cosh/sinh (otherwise) pair, s divided by the
        frequency so that the critically damped limit needs no special case."""
        sigma, beta, h0, h1 = self._sigma, self._beta, self._h0, self._h1
        if self._under:
            e = math.exp(sigma * tau)
            c, s = e * math.cos(beta * tau), e * math.sin(beta * tau) / beta
            b2 = -beta * beta
        else:
            c, s = _cosh_sinh_over(sigma, beta, tau)
            b2 = beta * beta
        y = h0 * c + h1 * s
        v = (sigma * h0 + h1) * c + (sigma * h1 + b2 * h0) * s
        return y, v

    # --- evaluation ----------------------------------------------------------

    def at(self, tau):
        """(y, y', y'') at ``tau`` s after the anchor."""
        yp, vp, s = self._particular(tau)
        yh, vh = self._homogeneous(tau)
        y, v = yp + yh, vp + vh
        return y, v, (self.C + self.A * s - self.K * y - self.mu * v) / self.J

    def forcing_sin(self, tau):
        """sin(omega*tau + theta), the shape of the sinusoidal moment."""
        return math.sin(self.omega * tau + self.theta)

    def integrals(self, tau):
        """(int_0^tau sin(theta) y' dtau, int_0^tau y'^2 dtau).

        Gauss-Legendre on cells of fixed length anchored at ``tau = 0``; the
        sums over whole cells are kept, so a result does not depend on the
        times at which it was asked for before.
        """
        cell = 1.2 / self.rate if self.rate > 0.0 else math.inf
        n = int(tau / cell) if tau < math.inf and cell < math.inf else 0
        cells = self._cells
        while len(cells) <= n:
            i = len(cells) - 1
            a, b = self._gauss(i * cell, (i + 1) * cell)
            cells.append((cells[i][0] + a, cells[i][1] + b))
        a, b = self._gauss(n * cell, tau)
        return cells[n][0] + a, cells[n][1] + b

    def _gauss(self, lo, hi):
        h = hi - lo
        if h <= 0.0:
            return 0.0, 0.0
        work = square = 0.0
        for x, w in zip(_GL_NODES, _GL_WEIGHTS):
            tau = lo + h * x
            v = self.at(tau)[1]
            work += w * self.forcing_sin(tau) * v
            square += w * v * v
        return h * work, h * square


def _cosh_sinh_over(sigma, beta, tau):
    """e^(sigma t) cosh(beta t) and e^(sigma t) sinh(beta t)/beta, without
    overflow for large beta*t and without cancellation for small beta."""
    fast = math.exp((sigma - beta) * tau)
    x = 2.0 * beta * tau
    if x > 50.0:  # the fast mode is below rounding of the slow one
        slow = math.exp((sigma + beta) * tau)
        return 0.5 * slow, 0.5 * slow / beta
    m = math.expm1(x)
    c = fast * (1.0 + 0.5 * m)
    s = 0.5 * fast * m / beta if beta > 0.0 else fast * tau
    return c, s
