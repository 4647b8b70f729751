"""The model's variables: names, Table 1 defaults, units and allowed ranges.

One table serves the physics (validation), the FMI binding (variable
registration) and the build script (units, min values and descriptions in
modelDescription.xml), so that the three can never disagree.

Defaults are Table 1 of Zardecki and Debowski (2017) as corrected in
fmu_src/README.md: the forced variant 4 (freeplay and dry friction).
"""

import math
from dataclasses import dataclass


class ParameterError(ValueError):
    """A value outside the range the physics allows; the message names both."""


# Largest phase, rad, the solvers resolve to 1e-10 rad: the spacing of
# doubles (ulp) is 2**-32 rad just below 2**20, so a phase rounds by at most
# 1.2e-10 rad, and the energy balance stays well inside the 1e-8 the model
# checks. Beyond it sin(omega*t + phi) loses the digits the solver needs.
PHASE_LIMIT = 2.0 ** 20


@dataclass(frozen=True)
class Variable:
    """One model variable.

    Parameters
    ----------
    name : str
        FMI variable name (fixed: other tools address it).
    start : float or int
        Start value (Table 1 for parameters).
    unit : str or None
        SI unit as written in the modelDescription UnitDefinitions.
    description : str
        One line for the modelDescription and the documentation.
    causality : str
        ``"parameter"``, ``"input"`` or ``"output"``.
    variability : str
        ``"fixed"`` (set before initialization only), ``"tunable"``,
        ``"continuous"`` or ``"discrete"``.
    type : str
        ``"Real"``, ``"Integer"`` or ``"Boolean"``.
    minimum : float or None
        Lower bound; ``min_inclusive`` tells whether it is allowed itself.
    maximum : float or None
        Upper bound, allowed itself.
    paper_name : str or None
        The name in the paper's Table 1, where it has one.
    reason : str or None
        Why a bound is where it is, when the physics alone does not say
        (a limit of the solver); told with a refusal.
    """

    name: str
    start: float
    unit: str
    description: str
    causality: str = "parameter"
    variability: str = "fixed"
    type: str = "Real"
    minimum: float = None
    min_inclusive: bool = True
    maximum: float = None
    paper_name: str = None
    reason: str = None

    def allowed(self):
        """The allowed range in words, e.g. ``'finite and > 0.0'`` or ``'0 or 1'``."""
        if self.type == "Integer":
            return " or ".join(str(i) for i in range(int(self.minimum), int(self.maximum) + 1))
        bounds = []
        if self.minimum is not None:
            bounds.append((">= " if self.min_inclusive else "> ") + repr(self.minimum))
        if self.maximum is not None:
            bounds.append("<= " + repr(self.maximum))
        return " and ".join(["finite", *bounds])

    def check(self, value):
        """Return ``value`` converted to the variable's type, or raise ParameterError."""
        what = f"{self.name} ({self.description}"
        what += f", {self.unit})" if self.unit else ")"
        if self.type == "Integer":
            if not (math.isfinite(value) and value == int(value) and self.minimum <= value <= self.maximum):
                raise ParameterError(f"{self.name} = {value!r} is not allowed: {what} must be {self.allowed()}")
            return int(value)
        value = float(value)
        ok = math.isfinite(value)
        if ok and self.minimum is not None:
            ok = value >= self.minimum if self.min_inclusive else value > self.minimum
        if ok and self.maximum is not None:
            ok = value <= self.maximum
        if not ok:
            reason = f" ({self.reason})" if self.reason else ""
            raise ParameterError(f"{self.name} = {value!r} is not allowed: {what} must be {self.allowed()}{reason}")
        return value


def _p(name, start, unit, description, paper_name=None, minimum=None, min_inclusive=True,
       variability="fixed", **kw):
    return Variable(name, start, unit, description, "parameter", variability,
                    minimum=minimum, min_inclusive=min_inclusive, paper_name=paper_name, **kw)


def _out(name, unit, description, type="Real"):
    variability = "discrete" if type == "Boolean" else "continuous"
    start = False if type == "Boolean" else 0.0
    return Variable(name, start, unit, description, "output", variability, type=type)


SOLVERS = ("exact", "karnopp")

PARAMETERS = {v.name: v for v in (
    _p("J", 0.5, "kg.m2", "moment of inertia of the wheel about the steering axis", "J",
       minimum=0.0, min_inclusive=False),
    _p("mu", 0.5, "N.m.s/rad", "viscous damping coefficient of the bearing", "Tlum", minimum=0.0),
    _p("k", 100.0, "N.m/rad", "torsional stiffness of the shaft", "K", minimum=0.0),
    _p("alpha_0", 0.01, "rad", "angular freeplay: half-width of the dead zone (total play 2*alpha_0)",
       "Luz", minimum=0.0),
    _p("M_TK0", 0.2, "N.m", "kinetic dry friction moment", "T_kin", minimum=0.0),
    _p("M_TS0", 0.2, "N.m", "maximum static dry friction moment", "T_stat", minimum=0.0),
    _p("epsilon", 1e-4, "rad/s", "hard-zeroing velocity window of the karnopp solver", "e",
       minimum=0.0, min_inclusive=False),
    _p("alpha_start", 0.0, "rad", "initial angle of torsion", "Alfa"),
    _p("alpha_dot_start", 0.0, "rad/s", "initial angular velocity"),
    _p("M_w0", 1.0, "N.m", "amplitude of the built-in sinusoidal generator", "Ampl",
       variability="tunable"),
    _p("omega", 1.0, "rad/s", "angular frequency of the built-in generator", "Omega",
       minimum=0.0, maximum=PHASE_LIMIT, variability="tunable",
       reason="beyond 2**20 rad/s the phase omega*t is not resolved to 1e-10 rad even for the first second"),
    _p("phi", 0.0, "rad", "phase of the built-in generator at t = 0", minimum=-PHASE_LIMIT,
       maximum=PHASE_LIMIT, variability="tunable",
       reason="beyond 2**20 rad sin(omega*t + phi) is not resolved to 1e-10 rad: give phi modulo 2*pi"),
    _p("luz_gen", 0.0, "N.m", "freeplay (dead zone) of the built-in generator", "Luz_gen",
       minimum=0.0, variability="tunable"),
    _p("solver", 0, None, "solver: 0 exact (events located in time), 1 karnopp (paper's hard zeroing)",
       type="Integer", minimum=0, maximum=len(SOLVERS) - 1),
    _p("h_karnopp", 1e-4, "s", "internal fixed step of the karnopp solver", minimum=0.0,
       min_inclusive=False),
)}

INPUTS = {v.name: v for v in (
    Variable("M_ext", 0.0, "N.m", "external moment, added to the generator's (held over a step)",
             "input", "continuous"),
)}

OUTPUTS = {v.name: v for v in (
    _out("alpha", "rad", "angle of torsion of the wheel"),
    _out("alpha_dot", "rad/s", "angular velocity of the wheel"),
    _out("M_w", "N.m", "total external moment M_gen + M_ext"),
    _out("M_spring", "N.m", "spring moment k*luz(alpha, alpha_0)"),
    _out("M_friction", "N.m", "dry friction moment (kinetic when slipping, holding moment when stuck), "
         "in J*alpha_ddot = M_w - M_spring - mu*alpha_dot - M_friction"),
    _out("stuck", None, "true while the wheel is stuck by static friction", type="Boolean"),
    _out("E_input", "J", "work done by M_w since the start"),
    _out("E_kinetic", "J", "kinetic energy J*alpha_dot^2/2"),
    _out("E_spring", "J", "spring energy k*luz(alpha, alpha_0)^2/2"),
    _out("E_viscous", "J", "energy dissipated by viscous damping since the start"),
    _out("E_friction", "J", "energy dissipated by dry friction since the start"),
)}

DEFAULTS = {name: v.start for name, v in PARAMETERS.items()}


def check_parameters(values):
    """Validate a mapping of parameter values; return a complete, typed dict.

    Unknown names raise ParameterError listing the known ones.
    """
    unknown = sorted(set(values) - set(PARAMETERS))
    if unknown:
        raise ParameterError(f"unknown parameter(s) {', '.join(unknown)}; "
                             f"known: {', '.join(PARAMETERS)}")
    full = dict(DEFAULTS)
    full.update({name: PARAMETERS[name].check(value) for name, value in values.items()})
    return full
