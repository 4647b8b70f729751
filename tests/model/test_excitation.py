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
        # |M_w0 sin(theta)| = luz_gen at theta = +-asin(r) and pi +- asin(r), modulo 2 pi: every one
        # crossed in (0, 10) s, then the first one at or after 10 s, where the loop stops
        r = math.asin(luz_gen / abs(M_w0))
        thetas = [base + 2 * math.pi * n for n in range(-1, 6) for base in (r, math.pi - r, math.pi + r, -r)]
        crossings = sorted((theta - phi) / omega for theta in thetas if theta > phi)
        inside = [c for c in crossings if c < 10.0]
        assert len(inside) == 13  # 20 rad of phase from 0.3 rad: three whole periods and one crossing more
        assert switches == pytest.approx([*inside, min(c for c in crossings if c >= 10.0)], abs=1e-12)
    else:
        assert switches == [math.inf]

def test_a_step_zero_frequency_generator_is_constant():
    assert piece(3.0, 1.0, 0.0, 0.5, 0.1) == (0.0, math.sin(0.5) - 0.1, math.inf)
