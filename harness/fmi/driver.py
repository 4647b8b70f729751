"""Lean fmpy driver for the SteeringPendulum co-simulation FMU, FMI 2.0 or FMI 3.0.

One :class:`FmuRunner` reads the model description and extracts the FMU once,
instantiates one ``fmpy.fmi2.FMU2Slave`` or ``fmpy.fmi3.FMU3Slave`` (by the
modelDescription's fmiVersion) and reuses it for every run with
``fmi2Reset``/``fmi3Reset``. The stepping loop calls ``fmi<n>DoStep`` and one
``fmi<n>Get<Type>`` per output type with pre-built ctypes arguments, which
costs a few microseconds per step where ``fmpy.simulate_fmu`` costs tens. The
two FMUs give the same results to the last bit.

Errors reported by the FMU are raised as :class:`FmuError`, whose message is
the text the FMU logged. Ctrl-C while the FMU runs stops the run between two
FMI calls, with KeyboardInterrupt (see :func:`deferred_interrupt`)::

    with FmuRunner("dist/SteeringPendulum.fmu") as runner:
        result = runner.run({"alpha_0": 0.0}, t_stop=20.0, step_size=1e-3)
        result["time"], result["alpha"], result["alpha_dot"]
"""

import contextlib
import ctypes
import itertools
import math
import os
import shutil
import signal
import struct
import threading
from pathlib import Path

import numpy as np
from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2Boolean, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2Integer, fmi2Real, fmi2True,
                       fmi2ValueReference)
from fmpy.fmi3 import FMU3Slave, fmi3Boolean, fmi3Float64, fmi3Int32, fmi3ValueReference
from fmpy.logging import addLoggerProxy

from ..errors import FmuError, FmuFileError

DEFAULT_OUTPUTS = ("alpha", "alpha_dot")

# Per FMI type (FMI 2.0's and 3.0's names): the ctypes element type and the numpy dtype it is recorded as.
_TYPES = {"Real": (fmi2Real, float), "Integer": (fmi2Integer, int), "Boolean": (fmi2Boolean, bool),
          "Float64": (fmi3Float64, float), "Int32": (fmi3Int32, int)}
_FMI3_BOOLEAN = (fmi3Boolean, bool)

# fmpy's C logger proxy (fmpy.logging.addLoggerProxy) holds one logger per process, the one given
# last, which gets the messages of every FMU instance. All runners therefore share one logger that lives
# as long as the process, and each instance has a componentEnvironment of its own, which the FMU passes
# back with each message: it names the runner whose log the message goes to.
_LOGS = {}  # componentEnvironment -> the log of the runner of that instance
_ENVIRONMENTS = itertools.count(1)


def _log_message(environment, _instance, status, _category, message):
    log = _LOGS.get(environment)
    if log is not None:
        log.append((status, (message or b"").decode("utf-8", "replace")))


_LOGGER = fmi2CallbackLoggerTYPE(_log_message)


class FmuRunner:
    """One reusable instance of an FMI 2.0 co-simulation FMU.

    Parameters
    ----------
    fmu_path : str or path-like
        The ``.fmu`` file.
    instance_name : str, optional
        FMI instance name (default: the model identifier).

    Use it as a context manager, or call :meth:`close`, to terminate and
    free the instance and delete the extracted files.

    Attributes
    ----------
    fmu : fmpy.fmi2.FMU2Slave or fmpy.fmi3.FMU3Slave
        The instance, for calls the runner does not wrap (FMU state).
    fmi3 : bool
        Whether the FMU is an FMI 3.0 one.
    variables : dict
        fmpy's model variables by name.
    log : list of (int, str)
        Status and text of what the FMU logged during the last runner call.
    unzip_dir : str
        Where the FMU is extracted.
    """

    def __init__(self, fmu_path, instance_name=None):
        self.log = []  # (status, message) logged by the FMU since the current driver call began
        self.fmu, self.unzip_dir = None, None
        self._environment = None  # the FMI 2.0 logger's componentEnvironment of this instance
        cwd = os.getcwd()
        try:
            with deferred_interrupt():
                self._load(fmu_path, instance_name)
        except KeyboardInterrupt:
            self.close()
            raise
        except Exception as e:
            # fmpy and ctypes raise anything from BadZipFile to bare Exception
            # for a corrupt, truncated or foreign file: one clear line instead.
            # fmpy changes into the binary's folder to load it and stays there
            # when that fails: go back before the folder is deleted.
            os.chdir(cwd)
            shutil.rmtree(self.unzip_dir or "", ignore_errors=True)
            reason = (str(e).strip().splitlines() or [type(e).__name__])[0]
            raise FmuFileError(f"cannot load FMU {fmu_path}: {reason}") from e
        self._fresh = True

    def _load(self, fmu_path, instance_name):
        self.model_description = read_model_description(str(fmu_path))
        self.variables = {v.name: v for v in self.model_description.modelVariables}
        self.unzip_dir = extract(str(fmu_path))
        for library in sorted(Path(self.unzip_dir, "binaries").glob("*/*.so")):
            _check_elf(library)
        identifier = self.model_description.coSimulation.modelIdentifier
        self.fmi3 = self.model_description.fmiVersion.startswith("3.")
        fmu = (FMU3Slave if self.fmi3 else FMU2Slave)(guid=self.model_description.guid, unzipDirectory=self.unzip_dir,
                                                      modelIdentifier=identifier,
                                                      instanceName=instance_name or identifier)
        # The FMU's own binary logs its errors whatever loggingOn says; pythonfmu's
        # (where the build kept it) drops every message without it.
        if self.fmi3:
            self._callbacks = None  # fmpy keeps the logMessage callback it makes
            fmu.instantiate(loggingOn=True, logMessage=self._on_log3)
        else:
            self._callbacks = self._make_callbacks()
            fmu.instantiate(callbacks=self._callbacks, loggingOn=True)
        self.fmu = fmu

    def _make_callbacks(self):
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = _LOGGER
        self._environment = next(_ENVIRONMENTS)
        callbacks.componentEnvironment = self._environment
        _LOGS[self._environment] = self.log
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        # The FMI logger is variadic (printf-style); fmpy's C proxy formats the
        # message before it reaches the Python callback.
        addLoggerProxy(ctypes.byref(callbacks))
        return callbacks

    def _on_log3(self, _environment, status, _category, message):
        self.log.append((status, (message or b"").decode("utf-8", "replace")))

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        """Terminate and free the instance, delete the extracted FMU."""
        if self.fmu is None:
            shutil.rmtree(self.unzip_dir or "", ignore_errors=True)
            return
        with deferred_interrupt():
            try:
                self.fmu.terminate()
            except FMICallException:
                pass  # terminating after a failed step may be refused; freeing is what matters
            self.fmu.freeInstance()
            _LOGS.pop(self._environment, None)
            self.fmu = None
            shutil.rmtree(self.unzip_dir, ignore_errors=True)

    def run(self, parameters, t_stop, step_size, M_ext=None, outputs=DEFAULT_OUTPUTS, start_time=0.0):
        """Simulate from ``start_time`` to ``t_stop`` with a fixed communication step.

        Parameters
        ----------
        parameters : dict
            Start values by variable name (other variables keep theirs).
        t_stop, step_size : float
            Stop time and communication step (s); ``t_stop - start_time``
            must be a whole number of steps.
        M_ext : array-like or callable, optional
            The input ``M_ext`` per step (held over the step, FMI 2.0): one
            value per step, or a function of the communication time.
        outputs : sequence of str
            Variables to record.
        start_time : float
            Start time (s).

        Returns
        -------
        dict of numpy.ndarray
            ``"time"`` and each output, at ``start_time`` and after every step.
        """
        self.start(parameters, start_time)
        return self.advance(start_time, t_stop, step_size, M_ext, outputs)

    def start(self, parameters, start_time=0.0):
        """Reset (if used before), set ``parameters`` and initialize at ``start_time``."""
        with self._fmi_calls():
            if not self._fresh:
                self.fmu.reset()
            self._fresh = False
            if self.fmi3:
                self.fmu.enterInitializationMode(startTime=start_time)
            else:
                self.fmu.setupExperiment(startTime=start_time)
                self.fmu.enterInitializationMode()
            for name, value in parameters.items():
                self._set(name, value)
            self.fmu.exitInitializationMode()

    def set(self, name, value):
        """Set one variable by name (type from the model description)."""
        with self._fmi_calls():
            self._set(name, value)

    def _set(self, name, value):
        variable = self._variable(name)
        getattr(self.fmu, f"set{variable.type}")([variable.valueReference], [value])

    def step(self, current_time, step_size):
        """One ``fmi<n>DoStep`` from ``current_time``, the FMU's own checks only."""
        with self._fmi_calls():
            self.fmu.doStep(current_time, step_size)

    def advance(self, t_start, t_stop, step_size, M_ext=None, outputs=DEFAULT_OUTPUTS):
        """Continue an initialized run from ``t_start`` (the FMU's current time) to ``t_stop``.

        Arguments as in :meth:`run`; the result starts with the sample at
        ``t_start``. Used after :meth:`start`, or after restoring an FMU state.
        """
        n = _step_count(t_start, t_stop, step_size)
        times = t_start + step_size * np.arange(n + 1)
        inputs = self._input_values(M_ext, times[:-1])
        channels = self._channels(outputs, n + 1)
        do_step = self._stepper()
        with self._fmi_calls() as interrupted:
            if inputs is not None:
                # The sample at t_start already sees the first step's input.
                set_input = self._input_setter()
                set_input(inputs[0])
            for channel in channels:
                channel.read(0)
            for i, t in enumerate(times[:-1].tolist(), start=1):
                if interrupted:
                    break
                if inputs is not None:
                    set_input(inputs[i - 1])
                do_step(t, step_size)
                for channel in channels:
                    channel.read(i)
        result = {"time": times}
        for channel in channels:
            result.update(channel.columns())
        return {name: result[name] for name in ("time", *outputs)}

    def _variable(self, name):
        try:
            return self.variables[name]
        except KeyError:
            raise ValueError(f"unknown variable {name!r}; known: {', '.join(self.variables)}") from None

    def _input_values(self, M_ext, times):
        if M_ext is None:
            return None
        values = np.array([M_ext(t) for t in times.tolist()] if callable(M_ext) else M_ext, dtype=float)
        if values.shape != times.shape:
            raise ValueError(f"M_ext needs one value per step ({times.size}), got shape {values.shape}")
        return values.tolist()

    def _stepper(self):
        """``do_step(t, h)``: one fmi2DoStep or fmi3DoStep, its arguments built once (FMI 3.0: no
        intermediateUpdate callback, so the step goes through its events)."""
        component = self.fmu.component
        if not self.fmi3:
            fmi2_do_step = self.fmu.fmi2DoStep
            return lambda t, h: fmi2_do_step(component, t, h, fmi2True)
        flags = [fmi3Boolean() for _ in range(3)]
        reached = fmi3Float64()
        tail = (*map(ctypes.byref, flags), ctypes.byref(reached))
        fmi3_do_step = self.fmu.fmi3DoStep
        return lambda t, h: fmi3_do_step(component, t, h, True, *tail)

    def _input_setter(self):
        fmi3 = self.fmi3
        value = ((fmi3Float64 if fmi3 else fmi2Real) * 1)()
        vrs = ((fmi3ValueReference if fmi3 else fmi2ValueReference) * 1)(self._variable("M_ext").valueReference)
        args = (self.fmu.component, vrs, 1, value, 1) if fmi3 else (self.fmu.component, vrs, 1, value)
        set_real = self.fmu.fmi3SetFloat64 if fmi3 else self.fmu.fmi2SetReal

        def set_input(x):
            value[0] = x
            set_real(*args)
        return set_input

    def _channels(self, outputs, n_samples):
        by_type = {}
        for name in outputs:
            by_type.setdefault(self._variable(name).type, []).append(name)
        return [_Channel(self.fmu, type_, [self.variables[n].valueReference for n in names], names, n_samples,
                         self.fmi3) for type_, names in by_type.items()]

    @contextlib.contextmanager
    def _fmi_calls(self):
        """Collect the FMU's log; re-raise fmpy's FMICallException as FmuError with it; hold Ctrl-C
        (:func:`deferred_interrupt`: the block may stop early when the list it gets is not empty)."""
        del self.log[:]
        with deferred_interrupt() as interrupted:
            try:
                yield interrupted
            except FMICallException as e:
                raise FmuError(e, [message for _, message in self.log]) from e


@contextlib.contextmanager
def deferred_interrupt():
    """Inside the block Ctrl-C (SIGINT) is noted, not raised; KeyboardInterrupt follows when it ends.

    The FMU's code may be Python running in this very interpreter: a
    KeyboardInterrupt raised inside it would fail the FMI call (fmi2Error)
    and leave the instance in error, a run then reported as failed. So the
    signal is noted in the list the block gets, which a loop of FMI calls
    checks between two calls (one fmi2DoStep takes well under a second), and
    raised once the block is left. Only in the main thread and when SIGINT
    has Python's default handler: elsewhere nothing changes.
    """
    noted = []
    if threading.current_thread() is not threading.main_thread() \
            or signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
        yield noted
        return
    previous = signal.signal(signal.SIGINT, lambda signum, frame: noted.append(signum))
    try:
        yield noted
    finally:
        signal.signal(signal.SIGINT, previous)
    if noted:
        raise KeyboardInterrupt


def _check_elf(path):
    """ValueError if the 64-bit little-endian ELF file ``path`` is shorter than its own headers say.

    dlopen maps such a file beyond its end and the process dies of SIGBUS at
    the first touch, before any error could be reported; other files are
    left to dlopen.
    """
    data = path.read_bytes()
    if data[:6] != b"\x7fELF\x02\x01":
        return
    if len(data) < 64:
        raise ValueError(f"{path.name} is truncated ({len(data)} bytes, shorter than an ELF header)")
    ph_offset, sh_offset = struct.unpack_from("<QQ", data, 32)
    ph_size, ph_count, sh_size, sh_count = struct.unpack_from("<HHHH", data, 54)
    need = max(sh_offset + sh_size * sh_count, ph_offset + ph_size * ph_count)
    if len(data) >= need:  # the program headers are there: add the segments they map
        segments = (struct.unpack_from("<Q16xQ", data, ph_offset + i * ph_size + 8) for i in range(ph_count))
        need = max([need, *(offset + size for offset, size in segments)])
    if len(data) < need:
        raise ValueError(f"{path.name} is truncated ({len(data)} bytes, its headers need {need})")


class _Channel:
    """The outputs of one FMI type, read by one pre-built fmi2Get<Type> (fmi3Get<Type>) call per sample."""

    def __init__(self, fmu, type_, vrs, names, n_samples, fmi3=False):
        c_type, self._dtype = _FMI3_BOOLEAN if fmi3 and type_ == "Boolean" else _TYPES[type_]
        buffer = (c_type * len(vrs))()
        self._get = getattr(fmu, f"fmi{3 if fmi3 else 2}Get{type_}")
        references = ((fmi3ValueReference if fmi3 else fmi2ValueReference) * len(vrs))(*vrs)
        self._args = (fmu.component, references, len(vrs), buffer, *((len(vrs),) if fmi3 else ()))
        self._buffer = np.ctypeslib.as_array(buffer)
        self._names = names
        self._samples = np.empty((n_samples, len(vrs)), dtype=self._buffer.dtype)

    def read(self, i):
        self._get(*self._args)
        self._samples[i] = self._buffer

    def columns(self):
        return {name: self._samples[:, j].astype(self._dtype) for j, name in enumerate(self._names)}


def _step_count(t_start, t_stop, step_size):
    """Number of steps from t_start to t_stop; ValueError unless whole and positive."""
    if not (math.isfinite(step_size) and step_size > 0.0):
        raise ValueError(f"step_size must be finite and > 0, got {step_size!r}")
    span = t_stop - t_start
    n = round(span / step_size)
    if n < 1 or abs(n * step_size - span) > 1e-9 * max(1.0, abs(span)):
        raise ValueError(f"t_stop - t_start = {span!r} s is not a positive whole number of steps of {step_size!r} s")
    return n
