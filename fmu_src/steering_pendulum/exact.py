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

from .events import DISTANCE, MARGIN, VELOCITY, bisect, event_function, first_zero, grid_index_after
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


def advance(m, state, t_end, with_energies, stop_at_event=False):
    """(The state at ``t_end`` (s), True); or (the state at the last event,
    False) after MAX_EVENTS events. ``with_energies``: whether the energies
    are carried (the motion does not depend on them). ``stop_at_event``:
    return (the state just after it, True) at the first stop (stick or
    reversal), freeplay edge or breakaway in ``(state.t, t_end]``, the
    instants where the motion changes non-smoothly (a generator switch, a
    kink of M_w only, is passed through)."""
    for _ in range(MAX_EVENTS):
        t, kind, last = _next_event(m, state, t_end)
        if kind == NO_EVENT:
            now = state.now if state.direction == 0.0 else (last[2], last[0], last[1])
            return _moved(state, t_end, now), True
        state = _handle(m, at_time(state, t), kind, with_energies)
        if stop_at_event and kind != SWITCH:
            return state, True
    return state, False


def quiet_plan(m, state):
    """What :func:`quiet_step` needs of the segment of ``state``, once per segment:
    ``(direction, t_a, spacing of the event search (inf: none), t_switch, the
    segment (slipping) or the MARGIN constants (stuck), offset, edge ahead (NaN:
    none), whether stops are searched)``."""
    s = state.direction
    searched = s == 0.0 or not m.smooth  # a smooth slip searches no stop
    spacing = state.spacing if searched else math.inf
    if s == 0.0:
        return s, state.t_a, spacing, state.t_switch, _stuck_data(m, state), 0.0, math.nan, True
    return s, state.t_a, spacing, state.t_switch, state.segment, state.offset, _next_edge(m, state), searched


def quiet_step(plan, t, now, rate, grid, t_end):
    """The step from ``t`` to ``t_end`` (s) when it meets no event by the very
    tests :func:`advance` makes: ``((y, y', y'') at t_end, rate there, grid)``;
    None when it may meet one (then :func:`advance` decides).

    ``plan`` is the :func:`quiet_plan` of the current segment, ``now`` is
    ``(y, y', y'')`` at ``t`` and ``rate`` the event function's rate of
    change there (VELOCITY's, y'', slipping; MARGIN's stuck). A step that the
    event search covers with one sample, at ``t_end`` (no point of its grid
    inside the step, no generator switch before ``t_end``), and whose sample
    shows no event, ends where that sample is: the result of :func:`advance`
    to the last bit, for one evaluation of the segment. Most communication
    steps are such steps.

    ``grid`` is the point of the search's grid that :func:`first_zero` would
    take first from some earlier time of this segment (``-inf``: none yet);
    the one it takes first from ``t`` is never earlier, so it is computed
    again only when ``grid`` is inside the step.
    """
    s, t_a, spacing, t_switch, segment_or_data, offset, edge, searched = plan
    if t_end > t_switch:
        return None
    if spacing < math.inf and grid < t_end:
        grid = t_a + grid_index_after(t, t_a, spacing) * spacing
        if grid < t_end:
            return None
    if s == 0.0:
        g, rate_end, _ = event_function(MARGIN, segment_or_data, t_end)
        if g < 0.0 or rate < 0.0 < rate_end:  # a breakaway, or a dip of the margin inside the step
            return None
        return now, rate_end, grid
    y, v, a = segment_at(segment_or_data, t_end - t_a)
    if searched and (s * v <= 0.0 or s * rate < 0.0 < s * a):  # a stop, or a dip of the velocity inside
        return None
    if not math.isnan(edge) and s * (y + offset - edge) >= 0.0:  # the freeplay edge reached
        return None
    return (y, v, a), a, grid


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
    data = _stuck_data(m, state)
    t_break, last = first_zero(MARGIN, data, state.t, event_function(MARGIN, data, state.t)[1], horizon, 1.0,
                               state.spacing, state.t_a, True)
    return t_break, NO_EVENT if t_break == math.inf else BREAKAWAY, last


def _stuck_data(m, state):
    """The constants of the stuck wheel's MARGIN: the net moment with the spring's at the anchored angle."""
    return _event_data(m, state, math.nan, state.C - m.k * luz(state.alpha_a, m.alpha_0))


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


def run_pieces(m, omega, alpha_start, alpha_dot_start, times, amplitudes, phases, offsets, alpha):
    """Drive the solver by a moment given per step as a sine and a constant.

    From ``times[i]`` to ``times[i + 1]`` the moment is ``amplitudes[i] *
    sin(omega * t + phases[i]) + offsets[i]``: a continuous input between
    its samples (each piece matched to a curve through them, see
    ``phaseplane.identification.input_model``), solved as exactly as the
    generator's sine; amplitudes of 0 give the held input of
    :func:`run_held`. The energies are not carried.

    Parameters
    ----------
    m : Model
    omega : float
        Angular frequency of every piece's sine, rad/s.
    alpha_start, alpha_dot_start : float
        State at ``times[0]``, rad and rad/s.
    times : sequence of float
        Sample times, s, increasing.
    amplitudes, phases, offsets : sequence of float
        Each step's sine amplitude (N.m), phase (rad) and constant (N.m); the last entries are not used.
    alpha : mutable sequence of float
        Receives the angle (rad) at every sample time.

    Returns
    -------
    int
        The number of samples written: ``len(times)``, or fewer if a step
        met more than MAX_EVENTS events.
    """
    state = anchor(m, (amplitudes[0], omega, phases[0], 0.0, offsets[0]), times[0], alpha_start, alpha_dot_start,
                   (0.0, 0.0, 0.0), DECIDE)
    alpha[0] = kinematics(state)[0]
    for i in range(1, len(times)):
        state = set_excitation(m, state, (amplitudes[i - 1], omega, phases[i - 1], 0.0, offsets[i - 1]), False)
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

    The current segment is a :class:`State` whose own time may lag: a step
    without events (:func:`quiet_step`) moves only ``_t``, ``_now`` (y, y',
    y'') and ``_rate``, and the State at ``_t`` is made when it is needed.
    """

    def __init__(self, params, M_ext, t, alpha, alpha_dot):
        self._model, self._state = _model_of(params), None
        self._set(anchor(self._model, _excitation_of(params, M_ext), t, alpha, alpha_dot, (0.0, 0.0, 0.0),
                         DECIDE))

    def _set(self, state):
        """Make ``state`` the current one; the energy cells kept belong to its segment."""
        if self._state is None or state.segment is not self._state.segment:
            self._cells = NO_CELLS
        self._state, self._t, self._now = state, state.t, state.now
        self._rate = state.now[2] if state.direction != 0.0 else _margin_rate(self._model, state)
        self._plan, self._grid = quiet_plan(self._model, state), -math.inf
        self._energies = None  # (E_input, E_viscous, E_friction) now, once asked for

    def _current(self):
        """The State now."""
        if self._state.t != self._t:
            self._state = _moved(self._state, self._t, self._now)
        return self._state

    def set_excitation(self, params, M_ext):
        """New generator settings or input from now on (the state is kept)."""
        state = set_excitation(self._model, self._current(), _excitation_of(params, M_ext), True)
        if state is not self._state:
            self._set(state)

    def advance(self, t_end, stop_at_event=False):
        """Advance to ``t_end`` (s), or with ``stop_at_event`` to the first event
        before it (see :func:`advance`; :attr:`time` tells where); return None,
        or a message if impossible."""
        quiet = quiet_step(self._plan, self._t, self._now, self._rate, self._grid, t_end)
        if quiet is not None:
            self._t, (self._now, self._rate, self._grid), self._energies = t_end, quiet, None
            return None
        state, done = advance(self._model, self._current(), t_end, True, stop_at_event)
        self._set(state)
        return None if done else too_many_events(t_end, state.t)

    # --- what the model checks a step by ------------------------------------

    def snapshot(self):
        """Everything :meth:`restore` needs to undo what follows (not JSON: see :meth:`get_state`)."""
        return self._state, self._t, self._now, self._rate, self._plan, self._grid, self._cells, self._energies

    def restore(self, snapshot):
        """Go back to a :meth:`snapshot` of this solver."""
        (self._state, self._t, self._now, self._rate, self._plan, self._grid, self._cells,
         self._energies) = snapshot

    def balance_point(self, snapshot):
        """``(t, alpha, alpha_dot, E_input, E_viscous, E_friction)`` where the energies were last
        integrated (the anchor of the current segment), if that is after ``snapshot``; else None."""
        state = self._state
        if state.segment is snapshot[0].segment:
            return None
        return (state.t_a, state.alpha_a, state.alpha_dot_a, *state.E_a)

    def kinematics(self):
        """(alpha, alpha_dot) now, rad and rad/s."""
        return self._now[0] + self._state.offset, self._now[1]

    @property
    def time(self):
        """The solver's time, s."""
        return self._t

    # --- outputs -------------------------------------------------------------

    def outputs(self, names):
        """The values of the outputs ``names`` now, as a list; KeyError for a name that is not one."""
        m, state, t = self._model, self._state, self._t
        alpha, alpha_dot = self._now[0] + state.offset, self._now[1]
        values = []
        for name in names:
            if name == "alpha":
                values.append(alpha)
            elif name == "alpha_dot":
                values.append(alpha_dot)
            elif name == "M_w":
                values.append(M_w(state.excitation, t))
            elif name == "M_spring":
                values.append(m.k * luz(alpha, m.alpha_0))
            elif name == "M_friction":
                values.append(net_moment(m, state.excitation, t, alpha) if state.direction == 0.0
                              else state.direction * m.M_TK0)
            elif name == "stuck":
                values.append(state.direction == 0.0)
            elif name == "E_kinetic":
                values.append(0.5 * m.J * alpha_dot ** 2)
            elif name == "E_spring":
                values.append(0.5 * m.k * luz(alpha, m.alpha_0) ** 2)
            else:
                if self._energies is None:
                    self._energies, self._cells = energies(m, self._current(), self._cells)
                values.append(self._energies[_ENERGIES[name]])
        return values

    # --- state ---------------------------------------------------------------

    def get_state(self):
        """The anchor of the current segment and the time: all the rest is
        derived, so a restored solver continues bit-identically."""
        s = self._state
        return {"t": self._t, "t_a": s.t_a, "alpha_a": s.alpha_a, "alpha_dot_a": s.alpha_dot_a,
                "direction": s.direction, "E_a": list(s.E_a)}

    # The entries of get_state(): name -> how many numbers.
    STATE_FIELDS = {"t": 1, "t_a": 1, "alpha_a": 1, "alpha_dot_a": 1, "direction": 1, "E_a": 3}

    @staticmethod
    def inconsistency(state):
        """Why a :meth:`get_state` dict of finite numbers is no state of this solver; None if it is one."""
        direction = state["direction"]
        if direction not in (-1.0, 0.0, 1.0):
            return f"direction = {direction!r} is not allowed: -1 or 1 (slipping) or 0 (stuck)"
        if direction == 0.0 and state["alpha_dot_a"] != 0.0:
            return f"a stuck segment (direction 0) with alpha_dot_a = {state['alpha_dot_a']!r} rad/s, not 0"
        if state["t_a"] > state["t"]:
            return f"the segment's start t_a = {state['t_a']!r} s is after its time t = {state['t']!r} s"
        return None

    @classmethod
    def from_state(cls, params, M_ext, state):
        """The solver of a :meth:`get_state` dict (checked by the caller: see :meth:`inconsistency`)."""
        solver = cls.__new__(cls)
        solver._model, solver._state = _model_of(params), None
        start = anchor(solver._model, _excitation_of(params, M_ext), state["t_a"], state["alpha_a"],
                       state["alpha_dot_a"], tuple(state["E_a"]), state["direction"])
        solver._set(at_time(start, state["t"]))
        return solver


def too_many_events(t_end, t):
    """Why a step to ``t_end`` (s) stopped at ``t``: more than MAX_EVENTS events."""
    return (f"more than {MAX_EVENTS} events (stops, breakaways, freeplay edges, generator switches) in "
            f"the step to t = {t_end!r} s (at t = {t!r} s): take shorter communication steps")


def _margin_rate(m, state):
    """The rate of the stuck wheel's MARGIN at ``state.t``, as :func:`_stuck_event` computes it."""
    return event_function(MARGIN, _stuck_data(m, state), state.t)[1]


# The integrated energies: their place in energies().
_ENERGIES = {"E_input": 0, "E_viscous": 1, "E_friction": 2}


def _model_of(p):
    return model(p["J"], p["mu"], p["k"], p["alpha_0"], p["M_TK0"], p["M_TS0"])


def _excitation_of(p, M_ext):
    return (p["M_w0"], p["omega"], p["phi"], p["luz_gen"], M_ext)
