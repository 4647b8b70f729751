"""The generator pieces agree with M_gen = luz(M_w0 sin(omega t + phi), luz_gen)."""

import math

import numpy as np
import pytest

from phaseplane.model.excitation import generator, piece


@pytest.mark.parametrize("M_w0, luz_gen", [(1.0, 0.3), (-0.8, 0.5), (1.0, 0.0), (0.5, 0.7)])
def test_pieces_reproduce_the_generator(M_w0, luz_gen):
    omega, phi, t = 2.0, 0.3, 0.0
    switches = []
    while t < 10.0:
        A, C, t_next = piece(t, M_w0, omega, phi, luz_gen)
        for s in np.linspace(t, min(t_next, 10.0), 7)[1:-1]:
            assert A * math.sin(omega * s + phi) + C == pytest.approx(generator(s, M_w0, omega, phi, luz_gen),
                                                                      abs=1e-15)
        switches.append(t_next)
        t = t_next
    if 0 < luz_gen < abs(M_w0):
        assert len(switches) == 4 * 10 * omega // (2 * math.pi) + 3 or len(switches) > 10
        for s in switches[:-1]:
            assert abs(M_w0 * math.sin(omega * s + phi)) == pytest.approx(luz_gen, abs=1e-12)
    else:
        assert switches == [math.inf]


def test_a_step_zero_frequency_generator_is_constant():
    assert piece(3.0, 1.0, 0.0, 0.5, 0.1) == (0.0, math.sin(0.5) - 0.1, math.inf)
