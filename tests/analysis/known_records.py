"""Records of known kind for the phase-plane readings, made independently of the code they test.

Each record is what a user would bring to ``phaseplane analyze``: time,
input moment and angle, sampled at a step that does not divide the forcing
period (some unevenly), from a clock that does not start at 0, with its
transient left in, no omega given, and white noise of 0 to 20 % of the
response's amplitude (half its steady peak-to-peak). Their kinds come from
their construction, not from the code under test:

- closed forms: sums of sinusoids whose frequency ratios are known (whole
  fractions of omega: period-N; an irrational one: quasi-periodic);
- the Ueda oscillator x'' + k x' + x**3 = B cos t and the two-well Duffing
  oscillator x'' + d x' - x + x**3 = g cos(1.2 t), integrated with scipy
  (DOP853, rtol 1e-10): period-1/2/3 where the stroboscopic sequence returns
  to itself to the integration's accuracy (checked in test_known_records.py
  on long runs), chaotic where the largest Lyapunov exponent of the
  variational equations is positive (Ueda 1979's attractor at k = 0.05,
  B = 7.5; Duffing at d = 0.3, g = 0.5);
- the forced van der Pol oscillator x'' - 0.2 (1 - x**2) x' + x = 0.2 cos(1.7 t),
  quasi-periodic (the forcing too weak to entrain the limit cycle: Lyapunov
  exponent 0, no return);
- the steering pendulum itself, through the FMU: Table 1's variants 1, 3
  and 4 (period-1 at omega = 1 rad/s), variant 4 at omega = 5 rad/s
  (period-2) and variant 2 at 7 rad/s (period-3), where the exact solver's
  stroboscopic sequence returns to rounding, and variant 2 at 1 rad/s
  (chaotic: two runs 1e-9 rad apart part exponentially);
- records that cannot be read, with the reason expected: too few periods,
  a transient that outlasts the record, noise above the motion.

:data:`RECORDS` maps a name to ``(kind, maker)``; ``maker(fmu_path)``
returns ``{"time", "M", "alpha"}`` (the FMU is only used by the pendulum's).
"""

import math

import numpy as np
from scipy.integrate import solve_ivp

GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0


def _noisy(alpha, fraction, seed):
    """alpha plus white noise of ``fraction`` of its amplitude (half its peak-to-peak after the first half)."""
    if not fraction:
        return alpha
    amplitude = 0.5 * np.ptp(alpha[alpha.size // 2 :])
    return alpha + fraction * amplitude * np.random.default_rng(seed).normal(size=alpha.size)


def _times(omega, periods, dt, jitter=0.0, seed=0):
    """Sample times over ``periods`` forcing periods at step dt, each moved by up to +-jitter*dt."""
    t = np.arange(0.0, periods * 2.0 * math.pi / omega, dt)
    if jitter:
        t = t + np.random.default_rng(seed + 1000).uniform(-jitter, jitter, t.size) * dt
        t[0] = max(t[0], 0.0)
    return t


def closed_form(response, omega, periods, dt, noise=0.0, jitter=0.0, clock=0.0, phase=0.0, seed=0):
    """A record forced by sin(omega t + phase) whose response is the closed form ``response(t)``."""
    def make(_fmu=None):
        t = _times(omega, periods, dt, jitter, seed)
        return {"time": t + clock, "M": np.sin(omega * t + phase), "alpha": _noisy(response(t), noise, seed)}
    return make


def ueda(k, B):
    """Right-hand side of x'' + k x' + x**3 = B cos t."""
    return lambda t, y: [y[1], -k * y[1] - y[0] ** 3 + B * math.cos(t)]


def duffing(t, y):
    """Two-well Duffing x'' + 0.3 x' - x + x**3 = 0.5 cos(1.2 t)."""
    return [y[1], -0.3 * y[1] + y[0] - y[0] ** 3 + 0.5 * math.cos(1.2 * t)]


def van_der_pol(t, y):
    """Forced van der Pol x'' - 0.2 (1 - x**2) x' + x = 0.2 cos(1.7 t)."""
    return [y[1], 0.2 * (1.0 - y[0] ** 2) * y[1] - y[0] + 0.2 * math.cos(1.7 * t)]


def integrated(rhs, omega, periods, dt, state=(0.5, 0.0), noise=0.0, jitter=0.0, clock=0.0, seed=0):
    """A record of an oscillator forced by cos(omega t), integrated from ``state`` (transient included)."""
    def make(_fmu=None):
        t = _times(omega, periods, dt, jitter, seed)
        solution = solve_ivp(rhs, (0.0, t[-1]), state, method="DOP853", rtol=1e-10, atol=1e-12, t_eval=t)
        return {"time": t + clock, "M": np.cos(omega * t), "alpha": _noisy(solution.y[0], noise, seed)}
    return make


def pendulum(variant, omega, periods, dt, noise=0.0, clock=0.0, seed=0):
    """A record of the FMU's pendulum (a paper variant, from rest) forced at omega, sampled every dt."""
    def make(fmu):
        from phaseplane.fmi.driver import FmuRunner
        from phaseplane.studies.variants import variant_parameters

        parameters = dict(variant_parameters(variant), omega=omega)
        t_stop = dt * math.floor(periods * 2.0 * math.pi / omega / dt)
        with FmuRunner(fmu) as runner:
            record = runner.run(parameters, t_stop=t_stop, step_size=dt, outputs=("M_w", "alpha"))
        return {"time": record["time"] + clock, "M": record["M_w"], "alpha": _noisy(record["alpha"], noise, seed)}
    return make


def p2(t):
    """The issue's period-2 response to forcing at 2 rad/s: 0.01 sin(2t) + 0.004 sin(t + 0.3)."""
    return 0.01 * np.sin(2 * t) + 0.004 * np.sin(t + 0.3)


def p3(t):
    """Period-3 response to forcing at 3 rad/s (sub-harmonics at 1 and 2 rad/s)."""
    return 0.01 * np.sin(3 * t - 0.2) + 0.003 * np.sin(t + 0.5) + 0.002 * np.sin(2 * t + 1.0)


def clipped(t):
    """Period-1 with flat tops, like a stick phase: 0.012 sin(t - 0.5) clipped at +-8 mrad."""
    return np.clip(0.012 * np.sin(t - 0.5), -0.008, 0.008)


def ringing(t):
    """Period-2 with a ringing transient at 5 rad/s decaying over ~20 s."""
    return p2(t) + 0.02 * np.exp(-0.05 * t) * np.sin(5.0 * t)


def quasi(t):
    """Quasi-periodic response to forcing at 1 rad/s: a component at the golden ratio of omega."""
    return 0.01 * np.sin(t - 0.3) + 0.004 * np.sin(GOLDEN * t + 0.2)


def linear(t):
    """Linear steady response 0.01 sin(t - 0.3)."""
    return 0.01 * np.sin(t - 0.3)


def slow_linear(t):
    """A lightly damped linear oscillator (free frequency 1.3 rad/s) still ringing at the record's end."""
    return 0.01 * np.sin(t - 0.3) + 0.02 * np.exp(-0.002 * t) * np.sin(1.3 * t)


RECORDS = {
    # closed forms
    "linear, clock at 1000 s": ("period-1", closed_form(linear, 1.0, 40, 0.0137, clock=1000.3)),
    "linear, 20 % noise, uneven": ("period-1", closed_form(linear, 1.0, 40, 0.0137, noise=0.2, jitter=0.3, seed=1)),
    "clipped, 5 % noise": ("period-1", closed_form(clipped, 1.0, 30, 0.01, noise=0.05, phase=0.7, seed=2)),
    "issue's period-2": ("period-2", closed_form(p2, 2.0, 60, 0.0137)),
    "issue's period-2, 10 % noise": ("period-2", closed_form(p2, 2.0, 60, 0.0137, noise=0.1, seed=3)),
    "period-2, ringing transient, 5 % noise": ("period-2", closed_form(ringing, 2.0, 80, 0.0173, noise=0.05, seed=4)),
    "period-3": ("period-3", closed_form(p3, 3.0, 90, 0.021, phase=0.4, clock=12.5)),
    "period-3, 20 % noise": ("period-3", closed_form(p3, 3.0, 120, 0.021, noise=0.2, seed=5)),
    "golden ratio": ("quasi-periodic", closed_form(quasi, 1.0, 300, 0.05, jitter=0.3, seed=6)),
    "golden ratio, 10 % noise": ("quasi-periodic", closed_form(quasi, 1.0, 300, 0.05, noise=0.1, seed=7)),
    "golden ratio, 20 % noise, clock": ("quasi-periodic",
                                        closed_form(quasi, 1.0, 300, 0.07, noise=0.2, clock=3600.0, seed=8)),
    # Ueda and Duffing oscillators, van der Pol
    "Ueda period-1": ("period-1", integrated(ueda(0.1, 2.0), 1.0, 60, 0.07)),
    "Ueda period-1, 20 % noise": ("period-1", integrated(ueda(0.1, 2.0), 1.0, 60, 0.07, noise=0.2, seed=9)),
    "Ueda period-2": ("period-2", integrated(ueda(0.2, 5.75), 1.0, 80, 0.07, clock=-50.0)),
    "Ueda period-2, 20 % noise": ("period-2", integrated(ueda(0.2, 5.75), 1.0, 80, 0.07, noise=0.2, seed=10)),
    "Ueda period-3, 5 % noise": ("period-3", integrated(ueda(0.1, 9.0), 1.0, 120, 0.05, noise=0.05, seed=11)),
    "Ueda period-3, 20 % noise, uneven": ("period-3", integrated(ueda(0.1, 9.0), 1.0, 120, 0.05, noise=0.2,
                                                                 jitter=0.3, seed=12)),
    "Ueda chaos": ("chaotic", integrated(ueda(0.05, 7.5), 1.0, 250, 0.1)),
    "Ueda chaos, 10 % noise": ("chaotic", integrated(ueda(0.05, 7.5), 1.0, 250, 0.1, noise=0.1, seed=13)),
    "Ueda chaos, 20 % noise, uneven": ("chaotic", integrated(ueda(0.05, 7.5), 1.0, 250, 0.1, noise=0.2,
                                                             jitter=0.3, clock=10.0, seed=14)),
    "Duffing chaos": ("chaotic", integrated(duffing, 1.2, 250, 0.09, state=(1.0, 0.0))),
    "Duffing chaos, 20 % noise": ("chaotic", integrated(duffing, 1.2, 250, 0.09, state=(1.0, 0.0), noise=0.2,
                                                        seed=15)),
    "van der Pol": ("quasi-periodic", integrated(van_der_pol, 1.7, 250, 0.05, state=(2.0, 0.0))),
    "van der Pol, 20 % noise": ("quasi-periodic", integrated(van_der_pol, 1.7, 250, 0.05, state=(2.0, 0.0),
                                                             noise=0.2, seed=16)),
    # the pendulum, through the FMU
    "variant 1": ("period-1", pendulum(1, 1.0, 30, 0.0137, clock=7.0)),
    "variant 3, paper's noise": ("period-1", pendulum(3, 1.0, 30, 0.01, noise=0.07, seed=17)),
    "variant 4 from rest, dt 0.01, omega 1.3": ("period-1", pendulum(4, 1.3, 40, 0.01)),
    "variant 4, omega 5, period-2, 5 % noise": ("period-2", pendulum(4, 5.0, 60, 0.0131, noise=0.05, seed=18)),
    "variant 2, omega 7, period-3": ("period-3", pendulum(2, 7.0, 90, 0.0101)),
    "variant 2 chaos": ("chaotic", pendulum(2, 1.0, 130, 0.05)),
    "variant 2 chaos, paper's noise": ("chaotic", pendulum(2, 1.0, 130, 0.05, noise=0.05, seed=19)),
    # what cannot be read
    "1.5 periods": ("undetermined", closed_form(linear, 1.0, 1.5, 0.01)),
    "chaos on 40 periods": ("undetermined", integrated(ueda(0.05, 7.5), 1.0, 40, 0.1)),
    "still ringing at the end": ("undetermined", closed_form(slow_linear, 1.0, 40, 0.02)),
    "noise 3 times the motion": ("undetermined", integrated(ueda(0.05, 7.5), 1.0, 250, 0.1, noise=3.0, seed=20)),
}
