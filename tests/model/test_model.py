"""The host-independent Pendulum: life cycle, errors, state, solvers."""

import math

import pytest

from phaseplane.model.model import Pendulum, StepError
from phaseplane.model.parameters import ParameterError


def run(parameters, t_end=3.0, h=1e-3, names=("alpha",)):
    model = Pendulum()
    for name, value in parameters.items():
        model.set(name, value)
    model.initialize(0.0)
    out = []
    for i in range(round(t_end / h)):
        model.do_step(i * h, h)
        out.append([model.get(n) for n in names])
    return out, model


def test_fixed_parameter_cannot_change_after_initialization_but_tunable_can():
    model = Pendulum()
    model.initialize(0.0)
    with pytest.raises(ParameterError, match="J is a fixed parameter"):
        model.set("J", 1.0)
    model.set("M_w0", 2.0)
    assert model.get("M_w0") == 2.0


@pytest.mark.parametrize("t, h, message", [(0.0, 0.0, "must be > 0"), (0.0, math.nan, "finite"),
                                           (0.5, 0.1, "does not match")])
def test_bad_steps_are_refused_with_the_reason(t, h, message):
    model = Pendulum()
    model.initialize(0.0)
    with pytest.raises(StepError, match=message):
        model.do_step(t, h)


def test_unknown_variable():
    with pytest.raises(ParameterError, match="unknown variable 'Q'"):
        Pendulum().set("Q", 1.0)


def test_state_round_trip_continues_identically():
    reference, _ = run({"alpha_start": 0.05}, t_end=4.0)
    first, model = run({"alpha_start": 0.05}, t_end=2.0)
    state = model.get_state()
    restored = Pendulum()
    restored.set_state(state)
    rest = []
    for i in range(2000, 4000):
        restored.do_step(i * 1e-3, 1e-3)
        rest.append([restored.get("alpha")])
    assert first + rest == reference


def test_static_friction_below_kinetic_acts_as_kinetic():
    """M_TS0 < M_TK0: a breakaway above M_TS0 but below M_TK0 would be pushed
    straight back to rest, so the wheel stays stuck until |M_net| > M_TK0."""
    out, _ = run({"M_TS0": 0.05, "M_TK0": 0.2, "alpha_0": 0.0}, t_end=1.0,
                 names=("stuck", "M_w", "M_spring"))
    first_slip = next(i for i, (stuck, *_) in enumerate(out) if not stuck)
    assert out[first_slip][1] == pytest.approx(0.2, abs=2e-3)  # sin(t) reaches M_TK0, not M_TS0
    assert all(abs(m - s) <= 0.2 + 1e-12 for stuck, m, s in out if stuck)


def test_karnopp_converges_to_exact_as_the_window_closes():
    exact, _ = run({}, t_end=2.0)
    errors = [max(abs(a[0] - b[0]) for a, b in zip(run({"solver": 1, "epsilon": e, "h_karnopp": 2e-5},
                                                       t_end=2.0)[0], exact))
              for e in (1e-2, 1e-3)]
    assert errors[1] < errors[0] / 3


def test_karnopp_without_friction_is_plain_rk4():
    """Variant 1: the window only drops the tiny viscous term near v = 0."""
    exact, _ = run({"alpha_0": 0.0, "M_TK0": 0.0, "M_TS0": 0.0}, t_end=1.0)
    karnopp, _ = run({"alpha_0": 0.0, "M_TK0": 0.0, "M_TS0": 0.0, "solver": 1, "epsilon": 1e-6,
                      "h_karnopp": 1e-4}, t_end=1.0)
    assert max(abs(a[0] - b[0]) for a, b in zip(karnopp, exact)) < 1e-9
