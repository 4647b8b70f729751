"""The readings on records of known kind (known_records.py), read as a user would: no omega, no transient,
no noise level given; and the kinds themselves checked without the code under test."""

import functools
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from phaseplane.analysis.readings import analyze

from known_records import RECORDS

# What an undetermined record's reason must say.
REASONS = {"1.5 periods": "too few periods", "chaos on 40 periods": "too few periods",
           "still ringing at the end": "still settling", "noise 3 times the motion": "noise too large"}


@functools.lru_cache(maxsize=None)
def reading(name, fmu):
    record = RECORDS[name][1](fmu)
    return record, analyze(record["time"], record["M"], record["alpha"])


# The records whose reading takes over some 9 s on two loaded cores (the long chaotic and period-3 ones).
SLOW = {"Ueda chaos", "Ueda chaos, 10 % noise", "Ueda chaos, 20 % noise, uneven", "Ueda period-3, 5 % noise",
        "Ueda period-3, 20 % noise, uneven", "Duffing chaos", "van der Pol, 20 % noise"}


@pytest.mark.parametrize("name", [pytest.param(name, marks=pytest.mark.slow) if name in SLOW else name
                                  for name in RECORDS])
def test_reading_is_the_records_kind(name, fmu_path):
    kind = RECORDS[name][0]
    record, readings = reading(name, str(fmu_path))
    strobe = readings["poincare"]
    assert strobe["classification"] == kind, strobe["reason"]
    # the label and the numbers agree
    if kind.startswith("period-"):
        assert strobe["period"] == strobe["distinct"] == int(kind[7:]) and strobe["reason"] == ""
        assert readings["chaos_01"] is None
    elif kind == "chaotic":
        assert strobe["period"] is None and readings["chaos_01"] >= 0.7 and strobe["determinism"] < 0.6
    elif kind == "quasi-periodic":
        assert strobe["period"] is None and readings["chaos_01"] <= 0.3 and strobe["determinism"] < 0.6
    else:
        assert strobe["period"] is None and strobe["reason"].startswith(REASONS[name] + ": ")
    # the forcing frequency was found in the input, and reported with the transient used
    t = record["time"]
    assert t[0] <= readings["t_transient"] < t[-1]
    cycles = (t[-1] - t[0]) * readings["omega"] / (2 * math.pi)
    assert abs(readings["omega_stderr"] / readings["omega"]) * cycles < 1e-3


def test_the_set_crosses_what_users_bring():
    kinds = [kind for kind, _ in RECORDS.values()]
    assert len(RECORDS) >= 30
    for kind in ("period-1", "period-2", "period-3", "quasi-periodic", "chaotic", "undetermined"):
        assert kinds.count(kind) >= 3, kind


# --- the kinds, checked independently of phaseplane.analysis ---------------------------------

def strobe_sequence(rhs, omega, periods, state, skip):
    """x at t = n T, n = skip..periods-1, integrated at rtol 1e-11."""
    T = 2 * math.pi / omega
    solution = solve_ivp(rhs, (0.0, periods * T), state, method="DOP853", rtol=1e-11, atol=1e-13,
                         t_eval=np.arange(skip, periods) * T)
    return solution.y[0]


@pytest.mark.slow
@pytest.mark.parametrize("k, B, period", [(0.1, 2.0, 1), (0.2, 5.75, 2), (0.1, 9.0, 3)])
def test_ueda_responses_return_after_their_period_only(k, B, period):
    from known_records import ueda

    x = strobe_sequence(ueda(k, B), 1.0, 400, (0.5, 0.0), 300)
    assert np.max(np.abs(x[period:] - x[:-period])) < 1e-6
    for shorter in range(1, period):
        assert np.min(np.abs(x[shorter:] - x[:-shorter])) > 1e-2


def largest_lyapunov(rhs, jacobian, omega, periods, state, skip=50):
    """Largest Lyapunov exponent (1/s): a tangent vector along the trajectory, renormalised every period."""
    def extended(t, y):
        return [*rhs(t, y[:2]), *(jacobian(y[:2]) @ y[2:])]

    T = 2 * math.pi / omega
    y = np.array([*state, 1.0, 0.0])
    total = 0.0
    for n in range(periods):
        y = solve_ivp(extended, (n * T, (n + 1) * T), y, method="DOP853", rtol=1e-9, atol=1e-12).y[:, -1]
        growth = np.linalg.norm(y[2:])
        y[2:] /= growth
        if n >= skip:
            total += math.log(growth)
    return total / ((periods - skip) * T)


@pytest.mark.slow
def test_chaotic_and_quasi_periodic_oscillators_by_their_lyapunov_exponent():
    from known_records import duffing, ueda, van_der_pol

    ueda_j = lambda y: np.array([[0.0, 1.0], [-3 * y[0] ** 2, -0.05]])  # noqa: E731
    duffing_j = lambda y: np.array([[0.0, 1.0], [1 - 3 * y[0] ** 2, -0.3]])  # noqa: E731
    vdp_j = lambda y: np.array([[0.0, 1.0], [-0.4 * y[0] * y[1] - 1, 0.2 * (1 - y[0] ** 2)]])  # noqa: E731
    assert largest_lyapunov(ueda(0.05, 7.5), ueda_j, 1.0, 250, (0.5, 0.0)) > 0.05
    assert largest_lyapunov(duffing, duffing_j, 1.2, 250, (1.0, 0.0)) > 0.05
    assert abs(largest_lyapunov(van_der_pol, vdp_j, 1.7, 250, (2.0, 0.0))) < 0.01


def pendulum_strobe(fmu, variant, omega, periods, alpha_start=0.0):
    from phaseplane.fmi.driver import FmuRunner
    from phaseplane.studies.variants import variant_parameters

    T = 2 * math.pi / omega
    with FmuRunner(fmu) as runner:
        record = runner.run(dict(variant_parameters(variant), omega=omega, alpha_start=alpha_start),
                            t_stop=periods * T, step_size=T / 32, outputs=("alpha",))
    return record["alpha"][::32]


@pytest.mark.parametrize("variant, omega, period", [(1, 1.0, 1), (3, 1.0, 1), (4, 1.3, 1), (4, 5.0, 2), (2, 7.0, 3)])
def test_pendulum_responses_return_after_their_period_only(fmu_path, variant, omega, period):
    x = pendulum_strobe(fmu_path, variant, omega, 150)[100:]
    assert np.max(np.abs(x[period:] - x[:-period])) < 1e-12
    for shorter in range(1, period):
        assert np.min(np.abs(x[shorter:] - x[:-shorter])) > 1e-4


def test_variant_2_at_table_1_parts_runs_started_1e_9_apart(fmu_path):
    a, b = (pendulum_strobe(fmu_path, 2, 1.0, 60, start) for start in (0.0, 1e-9))
    gap = np.abs(a - b)
    # exponential growth by more than 1e5 within 30 periods, then the attractor's size
    assert gap[30] > 1e5 * 1e-9 and np.max(gap) > 1e-3
