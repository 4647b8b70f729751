"""Properties of the exact solver over random valid parameters and inputs,
through the built FMU: finite outputs, closed energy balance, the stick
condition, and no dependence on the communication step."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from phaseplane.fmi.driver import FmuRunner
from phaseplane.model.parameters import OUTPUTS

T_END = 2.0


def _zero_or(lo, hi):
    return st.one_of(st.just(0.0), st.floats(lo, hi))


@st.composite
def pendulums(draw):
    """Valid parameters, zero ones and critical damping included."""
    J, k = draw(st.floats(0.01, 10.0)), draw(_zero_or(1e-3, 1000.0))
    mu = draw(st.one_of(_zero_or(1e-3, 20.0), st.just(2.0 * math.sqrt(J * k))))
    return {
        "J": J, "k": k, "mu": mu,
        "alpha_0": draw(_zero_or(1e-4, 0.05)),
        "M_TK0": draw(_zero_or(1e-3, 1.0)), "M_TS0": draw(_zero_or(1e-3, 1.0)),
        "M_w0": draw(st.floats(-2.0, 2.0)), "omega": draw(_zero_or(0.1, 50.0)),
        "phi": draw(st.floats(-math.pi, math.pi)), "luz_gen": draw(_zero_or(1e-3, 1.0)),
        "alpha_start": draw(st.floats(-0.1, 0.1)), "alpha_dot_start": draw(_zero_or(-1.0, 1.0)),
    }


@pytest.fixture(scope="module")
def module_runner(fmu_path):
    with FmuRunner(fmu_path) as runner:
        yield runner


PROPERTY_SETTINGS = settings(max_examples=60, deadline=None, derandomize=True,
                             suppress_health_check=[HealthCheck.function_scoped_fixture])


@PROPERTY_SETTINGS
@given(p=pendulums(), M_ext=st.floats(-1.0, 1.0))
def test_finite_balanced_and_stuck_only_within_static_friction(module_runner, p, M_ext):
    r = module_runner.run(p, T_END, 0.01, outputs=tuple(OUTPUTS), M_ext=np.full(200, M_ext))
    for name in OUTPUTS:
        assert np.all(np.isfinite(r[name].astype(float))), name
    stored = r["E_kinetic"] + r["E_spring"]
    residual = r["E_input"] - (stored - stored[0]) - r["E_viscous"] - r["E_friction"]
    scale = max(np.max(np.abs(r[n])) for n in ("E_input", "E_kinetic", "E_spring", "E_viscous", "E_friction"))
    assert np.max(np.abs(residual)) <= 1e-9 * max(scale, 1e-300)
    stuck = r["stuck"]
    M_net = r["M_w"] - r["M_spring"]
    M_S = max(p["M_TS0"], p["M_TK0"])  # see exact.py on M_TS0 < M_TK0
    assert np.all(np.abs(M_net[stuck]) <= M_S * (1 + 1e-12) + 1e-15)
    assert np.all(r["alpha_dot"][stuck] == 0.0)
    assert np.all(np.abs(r["M_friction"][~stuck]) == p["M_TK0"])


@PROPERTY_SETTINGS
@given(p=pendulums(), n_big=st.sampled_from([1, 2, 5]))
def test_one_big_step_equals_many_small_steps(module_runner, p, n_big):
    fine = module_runner.run(p, T_END, T_END / 400, outputs=("alpha", "alpha_dot"))
    coarse = module_runner.run(p, T_END, T_END / n_big, outputs=("alpha", "alpha_dot"))
    for name in ("alpha", "alpha_dot"):
        scale = max(1.0, np.max(np.abs(fine[name])))
        assert np.max(np.abs(coarse[name] - fine[name][::400 // n_big])) <= 1e-11 * scale, name
