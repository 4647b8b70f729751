"""Exact solution of eq. (14): no velocity window, events located in time.

The motion is a chain of *segments*. In each the mode is fixed and the
equation is linear with constant coefficients, solved in closed form
(:mod:`linear_ode`):

* slipping in direction ``s = sgn(alpha_dot)`` = +1 or -1, in one zone of
  the freeplay (left of ``-alpha_0``, inside, right of ``+alpha_0``)::

      J*alpha'' = M_w(t) - k*luz(alpha, alpha_0) - mu*alpha' - s*M_TK0

* stuck: ``alpha' = 0`` while ``|M_net| <= M_S``, with
  ``M_net = M_w(t) - k*luz(alpha, alpha_0)``.

A segment ends at the first event, located to the last digit of time:

* stop (slipping, ``alpha' = 0``): stick if ``|M_net| <= M_S``, otherwise
  slip back in the direction of ``M_net``;
* freeplay edge (slipping, ``alpha = +-alpha_0``): the stiffness switches;
* breakaway (stuck, ``|M_net| > M_S``): slip in the direction of ``M_net``;
* generator switch (``|M_w0*sin| = luz_gen``): the moment changes form.

The static threshold is ``M_S = max(M_TS0, M_TK0)``. With ``M_TS0 < M_TK0`` a
breakaway at ``|M_net| > M_TS0`` would meet a kinetic friction larger than
``|M_net|`` and be pushed straight back to zero velocity: the exact
(Filippov) solution stays stuck until ``|M_net|`` exceeds ``M_TK0``.
"""

import math

from .events import bisect, first_zero
from .excitation import generator, piece
from .linear_ode import LinearSegment
from .luz_tar import luz, sgn

# More events than this in one communication step means a Zeno-like chatter
# the closed forms cannot resolve, or a step longer than a second of wall
# time (an event costs about 0.5 ms); the step is refused instead.
MAX_EVENTS = 1000


class ExactSolver:
    """Event-driven exact solver; see the module docstring.

    Parameters
    ----------
    params : dict
        Parameter values by FMI name (see :mod:`parameters`).
    M_ext : float
        External moment held constant until :meth:`set_excitation`, N.m.
    t : float
        Start time, s.
    alpha, alpha_dot : float
        Start state, rad and rad/s.
    """

    def __init__(self, params, M_ext, t, alpha, alpha_dot):
        self._configure(params, M_ext)
        self._anchor(t, alpha, alpha_dot, (0.0, 0.0, 0.0), None)

    # --- set-up --------------------------------------------------------------

    def _configure(self, p, M_ext):
        self.J, self.mu, self.k, self.alpha_0 = p["J"], p["mu"], p["k"], p["alpha_0"]
        self.M_TK0 = p["M_TK0"]
        self.M_S = max(p["M_TS0"], p["M_TK0"])
        self._excitation = (p["M_w0"], p["omega"], p["phi"], p["luz_gen"], M_ext)
        self._zones = self.k > 0.0 and self.alpha_0 > 0.0
        # Without dry friction and freeplay nothing happens where the velocity
        # is zero: one linear ODE holds throughout, and a stop is no event.
        self._smooth = self.M_S == 0.0 and not self._zones

    def set_excitation(self, params, M_ext):
        """New generator settings or input from now on (the state is kept)."""
        if (params["M_w0"], params["omega"], params["phi"], params["luz_gen"], M_ext) == self._excitation:
            return
        alpha, alpha_dot = self._kinematics()
        energies = self._energies()
        self._configure(params, M_ext)
        self._anchor(self.t, alpha, alpha_dot, energies, self.direction or None)

    def _anchor(self, t, alpha, alpha_dot, energies, direction):
        """Start a segment at ``t``; ``direction`` None means: decide by the
        stick condition (0 stuck, +-1 slipping)."""
        M_w0, omega, phi, luz_gen, M_ext = self._excitation
        A, C_gen, self._t_switch = piece(t, M_w0, omega, phi, luz_gen)
        self.t = self.t_a = t
        self.alpha_a, self._alpha_dot_a, self._E_a = alpha, alpha_dot, energies
        self._A, self._C = A, M_ext + C_gen
        self._theta_a = omega * t + phi
        self._memo = self._memo_energies = (None, None)
        if direction is None:
            direction = sgn(alpha_dot) or self._breakaway_direction(t, alpha)
        self.direction = direction
        if direction == 0:
            self._segment = None
            self._spacing = 0.4 / omega if A and omega else math.inf
            return
        zone = self._zone_now = self._zone(alpha, direction)
        self._offset = zone * self.alpha_0
        K = self.k if zone or not self._zones else 0.0
        self._segment = LinearSegment(self.J, self.mu, K, self._C - direction * self.M_TK0, A, omega,
                                      self._theta_a, alpha - self._offset, alpha_dot)
        rate = self._segment.rate
        self._spacing = 0.4 / rate if rate > 0.0 else math.inf

    def _zone(self, alpha, direction):
        """-1, 0, +1: left of, inside, right of the dead zone; on an edge, the
        zone the motion enters."""
        if not self._zones:
            return 0
        a0 = self.alpha_0
        if alpha > a0 or (alpha == a0 and direction > 0):
            return 1
        if alpha < -a0 or (alpha == -a0 and direction < 0):
            return -1
        return 0

    def _net_moment(self, t, alpha):
        """M_net = M_w - k*luz(alpha, alpha_0), N.m."""
        return self.M_w(t) - self.k * luz(alpha, self.alpha_0)

    def _breakaway_direction(self, t, alpha):
        m = self._net_moment(t, alpha)
        return sgn(m) if abs(m) > self.M_S else 0.0

    # --- stepping ------------------------------------------------------------

    def advance(self, t_end):
        """Advance to ``t_end`` (s); return None, or a message if impossible."""
        for _ in range(MAX_EVENTS):
            event = self._next_event(t_end)
            if event is None:
                self.t = t_end
                return None
            self._handle(*event)
        return (f"more than {MAX_EVENTS} events (stops, breakaways, freeplay edges, generator switches) in "
                f"the step to t = {t_end!r} s (at t = {self.t!r} s): take shorter communication steps")

    def _next_event(self, t_end):
        horizon = min(t_end, self._t_switch)
        event = self._stuck_event(horizon) if self.direction == 0 else self._slip_event(horizon)
        if event is None and horizon < t_end:
            return horizon, "switch"
        return event

    def _slip_event(self, horizon):
        s, t0 = self.direction, self.t
        t_stop = None if self._smooth else first_zero(lambda t: self._at(t)[1:], t0, horizon, s, self._spacing,
                                                      self.t_a)
        edge = self._next_edge()
        if edge is not None:
            def past(t):
                return s * (self._at(t)[0] + self._offset - edge) >= 0.0
            t_hi = horizon if t_stop is None else t_stop
            if past(t_hi):  # alpha is monotonic before the stop
                return bisect(past, t0, t_hi), "edge"
        return None if t_stop is None else (t_stop, "stop")

    def _next_edge(self):
        """The freeplay edge ahead in the direction of motion, or None."""
        if not self._zones:
            return None
        zone, s = self._zone_now, self.direction
        if zone == s:
            return None
        return s * self.alpha_0 if zone == 0 else -s * self.alpha_0

    def _stuck_event(self, horizon):
        A, omega, M_S = self._A, self._excitation[1], self.M_S
        C = self._C - self.k * luz(self.alpha_a, self.alpha_0)

        def margin(t):  # M_S^2 - M_net^2 and its rate
            x = omega * (t - self.t_a) + self._theta_a
            m = A * math.sin(x) + C
            return M_S * M_S - m * m, -2.0 * m * A * omega * math.cos(x)

        t_break = first_zero(margin, self.t, horizon, 1.0, self._spacing, self.t_a, strict=True)
        return None if t_break is None else (t_break, "breakaway")

    def _handle(self, t, kind):
        self.t = t
        alpha, alpha_dot = self._kinematics()
        energies = self._energies()
        direction = self.direction
        if kind == "edge":
            alpha = self._next_edge()  # on the edge exactly, not a rounding away
        elif kind == "stop":
            alpha_dot, direction = 0.0, None
        elif kind == "breakaway":
            direction = sgn(self._net_moment(t, alpha))
        elif direction == 0:
            direction = None
        self._anchor(t, alpha, alpha_dot, energies, direction)

    # --- evaluation ----------------------------------------------------------

    def _at(self, t):
        """(y, y', y'') of the slipping segment at time t, memoised."""
        if self._memo[0] != t:
            self._memo = (t, self._segment.at(t - self.t_a))
        return self._memo[1]

    def _kinematics(self):
        if self.direction == 0:
            return self.alpha_a, 0.0
        y, v, _ = self._at(self.t)
        return y + self._offset, v

    def _energies(self):
        """(E_input, E_viscous, E_friction) at the current time, J, memoised."""
        if self._memo_energies[0] != self.t:
            self._memo_energies = (self.t, self._integrate_energies())
        return self._memo_energies[1]

    def _integrate_energies(self):
        E_in, E_visc, E_fric = self._E_a
        if self.direction == 0:
            return self._E_a
        alpha = self._kinematics()[0]
        work_sin, square = self._segment.integrals(self.t - self.t_a)
        d_alpha = alpha - self.alpha_a
        return (E_in + self._C * d_alpha + self._A * work_sin,
                E_visc + self.mu * square,
                E_fric + self.M_TK0 * abs(d_alpha))

    def M_w(self, t):
        """Total external moment M_gen + M_ext at time t, N.m."""
        M_w0, omega, phi, luz_gen, M_ext = self._excitation
        return generator(t, M_w0, omega, phi, luz_gen) + M_ext

    def output(self, name):
        """The value of output ``name`` (see parameters.OUTPUTS) now."""
        if name.startswith("E_"):
            if name == "E_kinetic":
                return 0.5 * self.J * self._kinematics()[1] ** 2
            if name == "E_spring":
                return 0.5 * self.k * luz(self._kinematics()[0], self.alpha_0) ** 2
            return self._energies()[("E_input", "E_viscous", "E_friction").index(name)]
        alpha, alpha_dot = self._kinematics()
        if name == "alpha":
            return alpha
        if name == "alpha_dot":
            return alpha_dot
        if name == "M_w":
            return self.M_w(self.t)
        if name == "M_spring":
            return self.k * luz(alpha, self.alpha_0)
        if name == "M_friction":
            return self._net_moment(self.t, alpha) if self.direction == 0 else self.direction * self.M_TK0
        if name == "stuck":
            return self.direction == 0
        raise KeyError(name)

    # --- state ---------------------------------------------------------------

    def get_state(self):
        """The anchor of the current segment and the time: all the rest is
        derived, so a restored solver continues bit-identically."""
        return {"t": self.t, "t_a": self.t_a, "alpha_a": self.alpha_a, "alpha_dot_a": self._alpha_dot_a,
                "direction": self.direction, "E_a": list(self._E_a)}

    @classmethod
    def from_state(cls, params, M_ext, state):
        solver = cls.__new__(cls)
        solver._configure(params, M_ext)
        solver._anchor(state["t_a"], state["alpha_a"], state["alpha_dot_a"], tuple(state["E_a"]),
                       state["direction"])
        solver.t = state["t"]
        return solver
