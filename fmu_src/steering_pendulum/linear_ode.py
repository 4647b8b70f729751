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
        self._init_modes()
        self._init_sinusoid()
        yf0, vf0 = self._forced(0.0, 1.0, 0.0, 0.0)[:2]
        h0 = y0 - yf0
        self._h0, self._h1 = h0, (v0 - vf0) - self._sigma * h0
        self.rate = max(self._natural_rate, omega if A else 0.0)
        self._cells = [(0.0, 0.0)]  # prefix integrals at multiples of cell

    # --- free modes ----------------------------------------------------------

    def _init_modes(self):
        J, mu, K = self.J, self.mu, self.K
        self._sigma = sigma = -0.5 * mu / J
        disc = mu * mu - 4.0 * J * K
        self._under = disc < 0.0
        self._beta = beta = math.sqrt(abs(disc)) / (2.0 * J)
        self._b2 = -beta * beta if self._under else beta * beta
        # Over-damped roots; the slow one from the product of the roots, K/J,
        # since sigma + beta cancels when K is small.
        self._lam2 = sigma - beta
        self._lam1 = K / (J * self._lam2) if self._lam2 else 0.0
        self._natural_rate = math.sqrt(K / J) if self._under else -self._lam2

    def _modes(self, tau):
        """(c, s, 1 - c) at ``tau``: c and s the solutions from (1, 0) and
        (0, 1) of the shifted free motion, e^(sigma t) times cos and sin/beta
        (under-damped), cosh and sinh/beta (over-damped) or 1 and t (critical);
        1 - c is computed without cancellation for the step response."""
        sigma, beta = self._sigma, self._beta
        if self._under:
            e, x = math.exp(sigma * tau), beta * tau
            return (e * math.cos(x), e * math.sin(x) / beta,
                    2.0 * e * math.sin(0.5 * x) ** 2 - math.expm1(sigma * tau))
        if beta == 0.0:
            e = math.exp(sigma * tau)
            return e, e * tau, -math.expm1(sigma * tau)
        c, s = _cosh_sinh_over(sigma, beta, tau)
        return c, s, -0.5 * (math.expm1(self._lam1 * tau) + math.expm1(self._lam2 * tau))

    # --- forced response -----------------------------------------------------

    def _init_sinusoid(self):
        J, mu, K, A, w = self.J, self.mu, self.K, self.A, self.omega
        # Undamped with a spring: the response from rest, written so that it
        # stays exact through resonance (omega -> sqrt(K/J)), where the
        # particular solution alone grows without bound.
        self._undamped_sine = A != 0.0 and mu == 0.0 and K > 0.0
        d = K - J * w * w
        den = d * d + (mu * w) ** 2
        self._P, self._Q = (A * d / den, -A * mu * w / den) if A and not self._undamped_sine else (0.0, 0.0)

    def _forced(self, tau, c, s, one_minus_c):
        """(y_f, y_f', sin(theta(tau))): a particular solution. With K > 0
        its constant part is the response from rest, (C/K)*(1 - c + sigma*s),
        so that a large static offset C/K does not cancel against the free
        motion."""
        C, J, mu, K = self.C, self.J, self.mu, self.K
        if K > 0.0:
            y, v = C / K * (one_minus_c + self._sigma * s), C / J * s
        elif mu > 0.0:
            y, v = C / mu * tau, C / mu
        else:
            y, v = 0.5 * C / J * tau * tau, C / J * tau
        if self.A == 0.0:
            return y, v, 0.0
        w, theta = self.omega, self.theta
        sn, cs = math.sin(w * tau + theta), math.cos(w * tau + theta)
        if self._undamped_sine:
            ys, vs = self._undamped_sine_from_rest(tau)
            return y + ys, v + vs, sn
        P, Q = self._P, self._Q
        return y + P * sn + Q * cs, v + w * (P * cs - Q * sn), sn

    def _undamped_sine_from_rest(self, tau):
        """Response from rest of J*y'' + K*y = A*sin(omega*tau + theta).

        With w0 = sqrt(K/J), d = w0 - omega, S = (w0 + omega)/2 and
        u = sin(d*tau/2)/(d/2) (= tau at resonance):
        y = A/J * (cos(theta) sin(w0 tau)/(w0 (w0 + omega)) - u cos(S tau + theta)/(w0 + omega)).
        """
        w, theta, w0 = self.omega, self.theta, self._beta
        d, total = w0 - w, w0 + w
        half = 0.5 * d * tau
        u = math.sin(half) / (0.5 * d) if d else tau
        phase = 0.5 * total * tau + theta
        gain = self.A / self.J
        y = gain * (math.cos(theta) * math.sin(w0 * tau) / (w0 * total) - u * math.cos(phase) / total)
        v = gain * (math.cos(theta) * math.cos(w0 * tau)
                    - math.cos(half) * math.cos(phase) + 0.5 * total * u * math.sin(phase)) / total
        return y, v

    # --- evaluation ----------------------------------------------------------

    def at(self, tau):
        """(y, y', y'') at ``tau`` s after the anchor."""
        c, s, one_minus_c = self._modes(tau)
        yf, vf, sn = self._forced(tau, c, s, one_minus_c)
        h0, h1, sigma = self._h0, self._h1, self._sigma
        y = yf + h0 * c + h1 * s
        v = vf + (sigma * h0 + h1) * c + (sigma * h1 + self._b2 * h0) * s
        return y, v, (self.C + self.A * sn - self.K * y - self.mu * v) / self.J

    def forcing_sin(self, tau):
        """sin(omega*tau + theta), the shape of the sinusoidal moment."""
        return math.sin(self.omega * tau + self.theta)

    def integrals(self, tau):
        """(int_0^tau sin(theta) y' dtau, int_0^tau y'^2 dtau).

        Gauss-Legendre on cells of fixed length anchored at ``tau = 0``; the
        sums over whole cells are kept, so a result does not depend on the
        times at which it was asked for before.
        """
        if self.rate == 0.0:  # polynomial solution: one rule over the whole span is exact
            return self._gauss(0.0, tau)
        cell = 1.2 / self.rate
        n = int(tau / cell)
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
