"""settled_from: the end of the transient, where the stroboscopic sequence stops drifting in units of its noise."""

import numpy as np

from phaseplane.analysis.transient import settled_from


def test_decay_onto_a_period_one_orbit_is_cut_where_it_sinks_into_the_noise():
    # x_n = 1 + 0.5^n + noise: the transient is 0.5^n, the noise sigma = 1e-3 on 16 phases
    n, sigma = np.arange(200), 1e-3
    rng = np.random.default_rng(0)
    points = (1.0 + 0.5 ** n)[:, None] + rng.normal(0.0, sigma, (200, 16))
    first = settled_from(points, np.full(points.shape, sigma), np.zeros(points.shape))
    # 0.5^n falls below sigma at n = 10; summed over 16 phases and many periods the test sees
    # somewhat less, never a transient several times the noise
    assert 8 <= first <= 16
    assert 0.5**first < 5 * sigma


def test_exact_approach_to_a_period_two_orbit():
    n = np.arange(120)
    orbit = np.where(n % 2, 1.0, -1.0)
    points = (orbit + 0.8**n)[:, None] * np.ones((1, 4))
    first = settled_from(points, np.zeros(points.shape), np.zeros(points.shape), rtol=1e-6)
    # exact data: settled once each return differs by no more than the rounding floor
    # rtol * max|x| = 1e-6 * 1.8: 0.36 * 0.8^n <= 1.8e-6 from n = 54.7
    assert 55 <= first <= 60


def test_chaotic_attractor_reached_from_far_away():
    # logistic map at r = 4 after 30 points drifting in from x = 50
    x = np.empty(400)
    x[:30] = np.linspace(50.0, 5.0, 30)
    x[30] = 0.3
    for j in range(31, 400):
        x[j] = 4 * x[j - 1] * (1 - x[j - 1])
    points = np.column_stack([x, np.roll(x, -1)])[:-1]
    assert settled_from(points, np.full(points.shape, 1e-3), np.zeros(points.shape)) == 30


def test_a_settled_record_and_a_short_one_start_at_0():
    points = np.random.default_rng(1).normal(0.0, 1e-3, (50, 8))
    noise = np.full(points.shape, 1e-3)
    assert settled_from(points, noise, np.zeros(points.shape)) == 0
    assert settled_from(points[:3], noise[:3], np.zeros((3, 8))) == 0
