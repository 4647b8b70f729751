"""phaseplane: torsional vibrations of a motorcycle steering system in the phase plane.

The SteeringPendulum FMU (FMI 2.0 co-simulation, the exact solution of the
paper's eq. 14 with freeplay and stick-slip friction) and its analyses, after
Żardecki and Dębowski, Archiwum Motoryzacji 76(2), 2017::

    import phaseplane as pp
    r = pp.simulate(t_stop=20, step=0.01, M_w0=1, omega=1)
    pp.analyze(r["time"], r["M_w"], r["alpha"], omega=1)["poincare"]

Functions (each the ``phaseplane`` command it names, with the same
defaults, :mod:`.defaults`, returning data instead of writing files; the
README says where a command's form differs):

- :func:`simulate`: one run of the FMU through fmpy -> structured array;
- :func:`analyze`: the phase-plane readings of a record of moment and angle;
- :func:`sweep`, :func:`frequency_response`, :func:`orbit_diagram`: studies
  of many runs on Dask -> pyarrow Tables;
- :func:`shimmy`: the pendulum on a relaxation-length tyre (a second FMU),
  co-simulated against the speed on Dask -> a ShimmyStudy;
- :func:`identify`: the model's parameters from a record;
- :func:`diagnose`: whether a record shows freeplay and dry friction;
- :func:`regress`: the FMU against reference results;
- :func:`build_fmu`, :func:`default_fmu`: the FMU itself.

Errors (:mod:`.errors`, beyond the ``ValueError`` of bad input):
:class:`ParameterError`, :class:`StepError`, :class:`FmuError`,
:class:`FmuFileError`, :class:`WorkerDied`, :class:`StoreInUse`,
:class:`UsageError`. The defaults the functions and the commands share are
in :mod:`.defaults`.

Sub-packages by role: :mod:`.model` (the physics, standard library only, the
code the FMU carries), :mod:`.fmi` (build, driver), :mod:`.analysis` (arrays
in, numbers out), :mod:`.studies`, :mod:`.identification`, :mod:`.plotting`,
:mod:`.cli`. Importing this package imports none of them: each is loaded on
first use, and nothing here touches global state (matplotlib backend,
logging, warnings filters).
"""

import importlib

__version__ = "0.2.0"

# Public name -> the module that defines it.
_API = {
    "simulate": "simulation",
    "analyze": "analysis.readings",
    "sweep": "studies.sweep",
    "frequency_response": "studies.freqresp",
    "orbit_diagram": "studies.orbit",
    "shimmy": "studies.shimmy",
    "identify": "identification.estimate",
    "diagnose": "identification.diagnose",
    "regress": "studies.regress",
    "RunSettings": "studies.settings",
    "read_record": "records",
    "write_record": "records",
    "build_fmu": "fmi.build",
    "default_fmu": "fmi.default_fmu",
    **{name: "errors" for name in ("ParameterError", "StepError", "FmuError", "FmuFileError", "WorkerDied",
                                   "StoreInUse", "UsageError")},
}
# The names under which the defining modules spell them.
_DEFINED_AS = {"build_fmu": "build"}

__all__ = ["__version__", *_API]


def __getattr__(name):
    if name not in _API:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{_API[name]}", __name__), _DEFINED_AS.get(name, name))
    globals()[name] = value  # looked up once
    return value


def __dir__():
    return sorted({*globals(), *_API})
