"""The errors the package raises beyond ``ValueError``, in one place (exported as ``phaseplane.<Name>``).

Most bad input is a plain ``ValueError`` (:mod:`phaseplane._validate`);
these name what else can go wrong, so that a caller can catch it:

- :class:`ParameterError` (a ``ValueError``): a model parameter or input out
  of its range; defined by the model the FMU carries (standard library only,
  so it cannot import this module), re-exported here;
- :class:`StepError` (a ``RuntimeError``): the model's solver refused a step
  (the plain-Python and compiled solvers of the identification raise it;
  through the FMU it arrives as an :class:`FmuError`); also the model's own;
- :class:`FmuError` (a ``RuntimeError``): an FMI call of the FMU returned
  discard, error or fatal; what the FMU logged is in its message;
- :class:`FmuFileError` (a ``ValueError``): the FMU file cannot be loaded;
- :class:`WorkerDied` (a ``ChildProcessError``): a worker process died
  while running a task;
- :class:`StoreInUse` (a ``ValueError``): another sweep is writing to the
  same result directory;
- :class:`UsageError` (a ``ValueError``): a mistake in what the user asked
  the ``phaseplane`` command for.

Standard library only.
"""

from .model.model import StepError
from .model.parameters import ParameterError

__all__ = ["ParameterError", "StepError", "FmuError", "FmuFileError", "WorkerDied", "StoreInUse", "UsageError"]


class FmuError(RuntimeError):
    """An FMI call returned discard, error or fatal.

    Attributes
    ----------
    function : str
        The FMI function, e.g. ``"fmi2SetReal"``.
    status : int
        Its return status (2 discard, 3 error, 4 fatal).
    messages : list of str
        What the FMU logged during the failing driver call.
    """

    def __init__(self, call_error, messages):
        self.function, self.status, self.messages = call_error.function, call_error.status, list(messages)
        super().__init__(f"{call_error} The FMU logged: " + ("\n".join(self.messages) or "nothing"))


class FmuFileError(ValueError):
    """The FMU file cannot be loaded: not a zip, truncated, or no usable binary or modelDescription."""


class WorkerDied(ChildProcessError):
    """A worker process died (its exit code or signal in the message) while running a task."""


class StoreInUse(ValueError):
    """Another sweep is writing to the same result directory."""


class UsageError(ValueError):
    """A mistake in what the user asked the command for; reported in one line, exit code 2."""
