"""How many input checks one ``analyze()`` call makes: each ``phaseplane._validate`` function, counted.

The record: 20,000 samples (200 s at 10 ms) of a linear oscillator forced
at 1 rad/s, its decaying transient and its steady response in closed form,
with seeded white noise of 1e-4 rad on the angle; ``analyze`` is called
with its defaults (omega, transient and noise found from the record) and
with them given; and a quasi-periodic record of as many samples (two
incommensurate tones), whose reading runs the 0-1 and determinism tests. Every call of a ``_validate`` function counts, those
made inside another check (``record`` calls ``same_length``, which calls
``signal``) too; ``--callers`` lists where they come from.

    python benchmarks/check_counts.py [--callers]
"""

import argparse
import collections
import functools
import inspect
import sys

import numpy as np

from phaseplane import _validate
from phaseplane.analysis.readings import analyze

# The checks, not their building blocks (the message ``require`` and the predicate ``is_int``).
CHECKS = [name for name, value in vars(_validate).items()
          if inspect.isfunction(value) and value.__module__ == _validate.__name__ and not name.startswith("_")
          and name not in ("require", "is_int")]


def oscillator_record(n=20_000, dt=0.01, omega=1.0, sigma=1e-4, seed=0):
    """(t, M_w, alpha) of J a'' + c a' + k a = sin(omega t) from rest, exact, plus white noise on alpha."""
    J, c, k = 0.1, 0.1, 1.0
    t = np.arange(n) * dt
    H = 1.0 / complex(k - J * omega**2, c * omega)
    steady = abs(H) * np.sin(omega * t + np.angle(H))
    # the homogeneous part that starts the motion from rest: a decaying oscillation
    decay, omega_d = c / (2 * J), np.sqrt(k / J - (c / (2 * J)) ** 2)
    a0, v0 = -abs(H) * np.sin(np.angle(H)), -abs(H) * omega * np.cos(np.angle(H))
    free = np.exp(-decay * t) * (a0 * np.cos(omega_d * t) + (v0 + decay * a0) / omega_d * np.sin(omega_d * t))
    alpha = steady + free + np.random.default_rng(seed).normal(0.0, sigma, n)
    return t, np.sin(omega * t), alpha


def count_checks(call):
    """{check name: calls} and {(check, caller "module:function")} made while ``call()`` runs."""
    counts, callers = collections.Counter(), collections.Counter()
    originals = {name: getattr(_validate, name) for name in CHECKS}

    def counted(name, function):
        @functools.wraps(function)
        def wrapper(*args, **kwargs):
            counts[name] += 1
            frame = sys._getframe(1)
            callers[name, f"{frame.f_globals.get('__name__', '?')}:{frame.f_code.co_name}"] += 1
            return function(*args, **kwargs)
        return wrapper

    try:
        for name, function in originals.items():
            setattr(_validate, name, counted(name, function))
        call()
    finally:
        for name, function in originals.items():
            setattr(_validate, name, function)
    return counts, callers


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--callers", action="store_true", help="list the calls by caller")
    args = parser.parse_args()
    t, M_w, alpha = oscillator_record()
    # a quasi-periodic response: the forcing at 10 rad/s and a tone at 10 sqrt(2) rad/s (318 map points,
    # enough for the 0-1 and determinism tests)
    quasi = np.sin(10 * t - 0.3) + 0.4 * np.sin(10 * np.sqrt(2) * t)
    cases = {"defaults (omega, transient, noise found)": lambda: analyze(t, M_w, alpha),
             "omega, t_transient, noise_sigma given": lambda: analyze(t, M_w, alpha, omega=1.0, t_transient=60.0,
                                                                     noise_sigma=1e-4),
             "a quasi-periodic record, defaults": lambda: analyze(t, np.sin(10 * t), quasi)}
    for label, call in cases.items():
        counts, callers = count_checks(call)
        print(f"analyze() of {t.size} samples, {label}: {sum(counts.values())} checks")
        for name in CHECKS:
            if counts[name]:
                print(f"  {name:12s} {counts[name]:4d}")
        if args.callers:
            for (name, caller), n in sorted(callers.items()):
                print(f"    {name:12s} {n:4d}  from {caller}")


if __name__ == "__main__":
    main()
