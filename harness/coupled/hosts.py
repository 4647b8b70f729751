"""SteeringShimmy.ssp in the two other hosts: libcosim (libcosimpy) and fmpy.ssp.

Both run Jacobi with a fixed step, the package's master's ``"jacobi"``
coupling (phaseplane.coupled.master), and differ from it and from each other
in their conventions, which these functions state and fold into one result
form, ``{"time": ..., "component.variable": ...}`` after every step:

- libcosim loads a variant as the SSP defines variants, from its own SSD
  (``variant2.ssd``; the archive is extracted for it): its parser applies
  only the first parameter binding of each component and libcosimpy cannot
  choose a parameter set by name. Other values go in as initial values.
  Time is in integer nanoseconds; after initialization it moves every
  output to its connected inputs before the first step (the master's
  ``exchange_at_start=True``).
- fmpy.ssp reads SystemStructure.ssd only and ignores parameter bindings:
  the variant's and the tyre's .ssv files are read here and given as its
  ``parameter_set``, each name prefixed with its component
  (``pendulum.alpha_0``). Every connector starts at 0.0 (no exchange at the
  start: ``exchange_at_start=False``), time is summed step by step
  (``time += step``, which may run one step past t_stop: that row is left
  out here) and a row is labelled with the time its step began (here: the
  time it ended).
"""

import tempfile
import zipfile
from pathlib import Path

import numpy as np

from .._extras import extra_imports
from .master import _step_count, split_name
from .ssp import TYRE_SET, variant_set

NS = 1_000_000_000
DEFAULT_OUTPUTS = ("pendulum.alpha", "pendulum.alpha_dot", "tyre.M_tyre")


def _values(variant_values, values):
    """``{component: {variable: value}}`` from ``{"component.variable": value}`` overrides."""
    for name, value in values.items():
        component, variable = split_name(name)
        variant_values.setdefault(component, {})[variable] = float(value)
    return variant_values


def set_values(ssp, variant):
    """The start values the SSP gives ``variant``: ``{"pendulum": {...}, "tyre": {...}}`` from its .ssv files."""
    from fmpy.ssp.ssd import read_ssv

    return {component: {p.name: float(p.value) for p in read_ssv(str(ssp), resource=resource).parameters}
            for component, resource in (("pendulum", variant_set(variant)), ("tyre", TYRE_SET))}


def run_libcosim(ssp, t_stop, step, variant=4, outputs=DEFAULT_OUTPUTS, values=None):
    """Run ``variant`` (1-4) of the SSP file ``ssp`` in libcosim from 0 to ``t_stop`` with steps of ``step`` s.

    ``values``: ``{"component.variable": value}`` set as initial values over
    the variant's (e.g. ``{"tyre.V": 10.0}``). Returns ``"time"`` and each of
    ``outputs`` after every step.
    """
    with extra_imports():  # libcosimpy: the "cosim" extra
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
        from libcosimpy.CosimObserver import CosimObserver

    n = _step_count(0.0, t_stop, step)
    log_output_level(CosimLogLevel.ERROR)
    with tempfile.TemporaryDirectory(prefix="ssp_") as tmp:
        with zipfile.ZipFile(ssp) as archive:
            archive.extractall(tmp)
        execution = CosimExecution.from_ssp_file(str(Path(tmp, f"variant{variant}.ssd")), round(step * NS))
        slaves = {info.name.decode(): info.index for info in execution.slave_infos()}
        refs = {name: {v.name.decode(): v.reference for v in execution.slave_variables(index)}
                for name, index in slaves.items()}
        for component, settings in _values({}, values or {}).items():
            for variable, value in settings.items():
                if not execution.real_initial_value(slaves[component], refs[component][variable], value):
                    raise ValueError(f"libcosim refused {component}.{variable} = {value!r}")
        observer = CosimObserver.create_last_value()
        execution.add_observer(observer)
        columns = [split_name(name) for name in outputs]
        rows = np.empty((n, len(outputs)))
        for i in range(n):
            if not execution.step(1):
                raise RuntimeError(f"libcosim failed the step from t = {i * step!r} s")
            rows[i] = [observer.last_real_values(slaves[c], [refs[c][v]])[0] for c, v in columns]
        del execution, observer  # before the extracted FMUs go
    return {"time": step * np.arange(1, n + 1), **{name: rows[:, j] for j, name in enumerate(outputs)}}


def run_fmpy_ssp(ssp, t_stop, step, variant=4, outputs=DEFAULT_OUTPUTS, values=None):
    """Run ``variant`` (1-4) of the SSP file ``ssp`` in fmpy.ssp; arguments and result as :func:`run_libcosim`."""
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import Parameter, ParameterSet

    n = _step_count(0.0, t_stop, step)
    start = _values(set_values(ssp, variant), values or {})
    parameters = [Parameter(name=f"{component}.{name}", value=value)
                  for component, settings in start.items() for name, value in settings.items()]
    result = simulate_ssp(str(ssp), stop_time=t_stop, step_size=step, parameter_set=ParameterSet(parameters=parameters))
    return {"time": step * np.arange(1, n + 1), **{name: np.asarray(result[name][:n], dtype=float) for name in outputs}}
