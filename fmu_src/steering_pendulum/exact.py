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

The solver is written as plain functions on floats and (named) tuples, the
state passed in and returned: the FMU runs them as they are (standard
library only), and the harness compiles the very same source with numba for
its fast simulations of a record (:func:`run_held`). :class:`ExactSolver` is
the stateful object the model uses.
"""

import math
from collections import namedtuple

from .events import DISTANCE, MARGIN, VELOCITY, bisect, event_function, first_zero
from .excitation import generator, piece
from .linear_ode import NO_CELLS, integrals, segment, segment_at
from .luz_tar import luz, sgn

# More events than this in one communication step means a Zeno-like chatter
# the closed forms cannot resolve, or a step longer than a second of wall
# time (an event costs about 0.5 ms); the step is refused instead.
MAX_EVENTS = 1000

# A direction of motion still to be decided by the stick condition.
DECIDE = 2.0
# What ends a segment.
NO_EVENT, STOP, EDGE, BREAKAWAY, SWITCH = 0, 1, 2, 3, 4

Model = namedtuple("Model", ("J", "mu", "k", "alpha_0", "M_TK0", "M_S", "zones", "smooth"))
Model.__doc__ = "The fixed parameters the solver uses (see :func:`model`)."

State = namedtuple("State", (
    "excitation",  # (M_w0, omega, phi, luz_gen, M_ext)
    "t_a", "alpha_a", "alpha_dot_a", "E_a",  # the anchor: time, state, (E_input, E_viscous, E_friction)
    "direction",  # +1, -1 slipping, 0 stuck
    "zone", "offset",  # freeplay zone -1, 0, +1; alpha = offset + y (the anchored angle while stuck)
    "A", "C", "t_switch", "theta_a",  # the moment A*sin(omega*t + phi) + C until t_switch; its phase at t_a
    "spacing",  # sampling interval of the event search, s
    "segment",  # the solution y(t - t_a) (linear_ode.Segment; at rest while stuck)
    "t", "now",  # the current time and (y, y', y'') there
))
State.__doc__ = "The solver's state: the current segment's anchor and the time (see :func:`anchor`)."


def model(J, mu, k, alpha_0, M_TK0, M_TS0):
    """The solver's view of the parameters (SI units, see :mod:`parameters`)."""
    M_S, zones = max(M_TS0, M_TK0), k > 0.0 and alpha_0 > 0.0
    # Without dry friction and freeplay nothing happens where the velocity is
    # zero: one linear ODE holds throughout, and a stop is no event.
    return Model(J, mu, k, alpha_0, M_TK0, M_S, zones, M_S == 0.0 and not zones)


# --- segments ----------------------------------------------------------------

def anchor(m, excitation, t, alpha, alpha_dot, energies, direction):
    """Start a segment at ``t`` (s) from ``alpha`` (rad), ``alpha_dot`` (rad/s)
    with the energies so far (J); ``direction`` DECIDE means: decide by the
    stick condition (0 stuck, +-1 slipping)."""
    M_w0, omega, phi, luz_gen, M_ext = excitation
    A, C_gen, t_switch = piece(t, M_w0, omega, phi, luz_gen)
    C = M_ext + C_gen
    theta_a = omega * t + phi
    if direction == DECIDE:
        direction = sgn(alpha_dot)
        if direction == 0.0:
            direction = _breakaway_direction(m, excitation, t, alpha)
    if direction == 0.0:
        spacing = 0.4 / omega if A != 0.0 and omega != 0.0 else math.inf
        rest = segment(m.J, m.mu, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        return State(excitation, t, alpha, alpha_dot, energies, 0.0, 0.0, alpha, A, C, t_switch, theta_a,
                     spacing, rest, t, (0.0, 0.0, 0.0))
    zone = _zone(m, alpha, direction)
    offset = zone * m.alpha_0
    K = m.k if zone != 0.0 or not m.zones else 0.0
    seg = segment(m.J, m.mu, K, C - direction * m.M_TK0, A, omega, theta_a, alpha - offset, alpha_dot)
    spacing = 0.4 / seg.rate if seg.rate > 0.0 else math.inf
    return State(excitation, t, alpha, alpha_dot, energies, direction, zone, offset, A, C, t_switch, theta_a,
                 spacing, seg, t, segment_at(seg, 0.0))


def _zone(m, alpha, direction):
    """-1, 0, +1: left of, inside, right of the dead zone; on an edge, the
    zone the motion enters."""
    if not m.zones:
        return 0.0
    a0 = m.alpha_0
    if alpha > a0 or (alpha == a0 and direction > 0.0):
        return 1.0
    if alpha < -a0 or (alpha == -a0 and direction < 0.0):
        return -1.0
    return 0.0


def M_w(excitation, t):
    """Total external moment M_gen + M_ext at time t, N.m."""
    M_w0, omega, phi, luz_gen, M_ext = excitation
    return generator(t, M_w0, omega, phi, luz_gen) + M_ext


def net_moment(m, excitation, t, alpha):
    """M_net = M_w - k*luz(alpha, alpha_0), N.m."""
    return M_w(excitation, t) - m.k * luz(alpha, m.alpha_0)


def _breakaway_direction(m, excitation, t, alpha):
    moment = net_moment(m, excitation, t, alpha)
    return sgn(moment) if abs(moment) > m.M_S else 0.0


def at_time(state, t):
    """The state at time ``t`` (s) of its segment."""
    now = state.now if state.direction == 0.0 else segment_at(state.segment, t - state.t_a)
    return _moved(state, t, now)


def _moved(state, t, now):
    return State(state.excitation, state.t_a, state.alpha_a, state.alpha_dot_a, state.E_a, state.direction,
                 state.zone, state.offset, state.A, state.C, state.t_switch, state.theta_a, state.spacing,
                 state.segment, t, now)


def kinematics(state):
    """(alpha, alpha_dot) now, rad and rad/s."""
    return state.now[0] + state.offset, state.now[1]


def energies(m, state, cells):
    """((E_input, E_viscous, E_friction) now, J; cells): ``cells`` as for
    linear_ode.integrals, NO_CELLS or those returned for this segment before."""
    if state.direction == 0.0:
        return state.E_a, cells
    E_in, E_visc, E_fric = state.E_a
    work_sin, square, cells = integrals(state.segment, state.t - state.t_a, cells)
    d_alpha = kinematics(state)[0] - state.alpha_a
    return (E_in + state.C * d_alpha + state.A * work_sin, E_visc + m.mu * square,
            E_fric + m.M_TK0 * abs(d_alpha)), cells


# --- stepping ----------------------------------------------------------------

def set_excitation(m, state, excitation, with_energies):
    """The state with new generator settings or input from now on
    ``(M_w0, omega, phi, luz_gen, M_ext)``; the motion goes on."""
    if excitation == state.excitation:
        return state
    alpha, alpha_dot = kinematics(state)
    E = energies(m, state, NO_CELLS)[0] if with_energies else state.E_a
    return anchor(m, excitation, state.t, alpha, alpha_dot, E,
                  state.direction if state.direction != 0.0 else DECIDE)


def advance(m, state, t_end, with_energies):
    """(The state at ``t_end`` (s), True); or (the state at the last event,
    False) after MAX_EVENTS events. ``with_energies``: whether the energies
    are carried (the motion does not depend on them)."""
    for _ in range(MAX_EVENTS):
        t, kind, last = _next_event(m, state, t_end)
        if kind == NO_EVENT:
            now = state.now if state.direction == 0.0 else (last[2], last[0], last[1])
            return _moved(state, t_end, now), True
        state = _handle(m, at_time(state, t), kind, with_energies)
    return state, False


def _next_event(m, state, t_end):
    """(time, kind, the event function at the horizon) of the segment's next event before ``t_end``."""
    horizon = min(t_end, state.t_switch)
    if state.direction == 0.0:
        t, kind, last = _stuck_event(m, state, horizon)
    else:
        t, kind, last = _slip_event(m, state, horizon)
    if kind == NO_EVENT and horizon < t_end:
        return horizon, SWITCH, last
    return t, kind, last


def _slip_event(m, state, horizon):
    s, t0 = state.direction, state.t
    edge = _next_edge(m, state)
    data = _event_data(m, state, edge, state.C)
    if m.smooth:  # a stop is no event: the state at the horizon
        t_stop, last = math.inf, event_function(VELOCITY, data, horizon)
    else:
        t_stop, last = first_zero(VELOCITY, data, t0, state.now[2], horizon, s, state.spacing, state.t_a, False)
    if not math.isnan(edge):  # an edge ahead; alpha is monotonic before the stop
        t_hi = horizon if t_stop == math.inf else t_stop
        # alpha - edge at t_hi: at the horizon from the search's last sample (y, the third value)
        distance = last[2] + state.offset - edge if t_stop == math.inf else event_function(DISTANCE, data, t_hi)[0]
        if s * distance >= 0.0:
            return bisect(DISTANCE, data, 0, -s, False, t0, t_hi), EDGE, last
    if t_stop == math.inf:
        return t_stop, NO_EVENT, last
    return t_stop, STOP, last


def _next_edge(m, state):
    """The freeplay edge ahead in the direction of motion, rad; NaN if none."""
    zone, s = state.zone, state.direction
    if not m.zones or zone == s:
        return math.nan
    return s * m.alpha_0 if zone == 0.0 else -s * m.alpha_0


def _stuck_event(m, state, horizon):
    data = _event_data(m, state, math.nan, state.C - m.k * luz(state.alpha_a, m.alpha_0))
    t_break, last = first_zero(MARGIN, data, state.t, event_function(MARGIN, data, state.t)[1], horizon, 1.0,
                               state.spacing, state.t_a, True)
    return t_break, NO_EVENT if t_break == math.inf else BREAKAWAY, last


def _event_data(m, state, edge, C):
    """The constants of the event functions (events.event_function) of the segment; C: the constant moment, N.m."""
    return (state.segment, state.t_a, state.offset, edge, state.A, C, state.excitation[1], state.theta_a, m.M_S)


def _handle(m, state, kind, with_energies):
    """The segment that starts at the event ``kind`` at ``state.t``."""
    t = state.t
    alpha, alpha_dot = kinematics(state)
    E = energies(m, state, NO_CELLS)[0] if with_energies else state.E_a
    direction = state.direction
    if kind == EDGE:
        alpha = _next_edge(m, state)  # on the edge exactly, not a rounding away
    elif kind == STOP:
        alpha_dot, direction = 0.0, DECIDE
    elif kind == BREAKAWAY:
        direction = sgn(net_moment(m, state.excitation, t, alpha))
    elif direction == 0.0:
        direction = DECIDE
    return anchor(m, state.excitation, t, alpha, alpha_dot, E, direction)


def run_held(m, generator, alpha_start, alpha_dot_start, times, moments, alpha):
    """Drive the solver by a sampled moment, each sample held over the step that follows it.

    The FMI 2.0 co-simulation rule for the input ``M_ext``: ``moments[i]``
    acts from ``times[i]`` to ``times[i + 1]``. The energies are not carried.

    Parameters
    ----------
    m : Model
    generator : tuple of float
        The built-in generator ``(M_w0, omega, phi, luz_gen)`` (N.m, rad/s, rad, N.m).
    alpha_start, alpha_dot_start : float
        State at ``times[0]``, rad and rad/s.
    times, moments : sequence of float
        Sample times (s, increasing) and moments M_ext (N.m).
    alpha : mutable sequence of float
        Receives the angle (rad) at every sample time.

    Returns
    -------
    int
        The number of samples written: ``len(times)``, or fewer if a step
        met more than MAX_EVENTS events.
    """
    M_w0, omega, phi, luz_gen = generator
    state = anchor(m, (M_w0, omega, phi, luz_gen, moments[0]), times[0], alpha_start, alpha_dot_start,
                   (0.0, 0.0, 0.0), DECIDE)
    alpha[0] = kinematics(state)[0]
    for i in range(1, len(times)):
        state = set_excitation(m, state, (M_w0, omega, phi, luz_gen, moments[i - 1]), False)
        state, done = advance(m, state, times[i], False)
        if not done:
            return i
        alpha[i] = kinematics(state)[0]
    return len(times)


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
        self._model, self._state = _model_of(params), None
        self._set(anchor(self._model, _excitation_of(params, M_ext), t, alpha, alpha_dot, (0.0, 0.0, 0.0),
                         DECIDE))

    def _set(self, state):
        """Make ``state`` the current one; the energy cells kept belong to its segment."""
        if self._state is None or state.segment is not self._state.segment:
            self._cells = NO_CELLS
        self._state = state
        self._energies = None  # (E_input, E_viscous, E_friction) now, once asked for

    def set_excitation(self, params, M_ext):
        """New generator settings or input from now on (the state is kept)."""
        state = set_excitation(self._model, self._state, _excitation_of(params, M_ext), True)
        if state is not self._state:
            self._set(state)

    def advance(self, t_end):
        """Advance to ``t_end`` (s); return None, or a message if impossible."""
        state, done = advance(self._model, self._state, t_end, True)
        self._set(state)
        if done:
            return None
        return (f"more than {MAX_EVENTS} events (stops, breakaways, freeplay edges, generator switches) in "
                f"the step to t = {t_end!r} s (at t = {state.t!r} s): take shorter communication steps")

    def output(self, name):
        """The value of output ``name`` (see parameters.OUTPUTS) now."""
        m, state = self._model, self._state
        if name in _ENERGIES:
            if self._energies is None:
                self._energies, self._cells = energies(m, state, self._cells)
            return self._energies[_ENERGIES[name]]
        alpha, alpha_dot = kinematics(state)
        if name == "alpha":
            return alpha
        if name == "alpha_dot":
            return alpha_dot
        if name == "M_w":
            return M_w(state.excitation, state.t)
        if name == "M_spring":
            return m.k * luz(alpha, m.alpha_0)
        if name == "M_friction":
            return net_moment(m, state.excitation, state.t, alpha) if state.direction == 0.0 \
                else state.direction * m.M_TK0
        if name == "stuck":
            return state.direction == 0.0
        if name == "E_kinetic":
            return 0.5 * m.J * alpha_dot ** 2
        if name == "E_spring":
            return 0.5 * m.k * luz(alpha, m.alpha_0) ** 2
        raise KeyError(name)

    # --- state ---------------------------------------------------------------

    def get_state(self):
        """The anchor of the current segment and the time: all the rest is
        derived, so a restored solver continues bit-identically."""
        s = self._state
        return {"t": s.t, "t_a": s.t_a, "alpha_a": s.alpha_a, "alpha_dot_a": s.alpha_dot_a,
                "direction": s.direction, "E_a": list(s.E_a)}

    @classmethod
    def from_state(cls, params, M_ext, state):
        solver = cls.__new__(cls)
        solver._model, solver._state = _model_of(params), None
        start = anchor(solver._model, _excitation_of(params, M_ext), state["t_a"], state["alpha_a"],
                       state["alpha_dot_a"], tuple(state["E_a"]), state["direction"])
        solver._set(at_time(start, state["t"]))
        return solver


# The integrated energies: their place in energies().
_ENERGIES = {"E_input": 0, "E_viscous": 1, "E_friction": 2}


def _model_of(p):
    return model(p["J"], p["mu"], p["k"], p["alpha_0"], p["M_TK0"], p["M_TS0"])


def _excitation_of(p, M_ext):
    return (p["M_w0"], p["omega"], p["phi"], p["luz_gen"], M_ext)
