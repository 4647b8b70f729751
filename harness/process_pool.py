"""Worker processes for the work that does not run on Dask, with progress, Ctrl-C and errors in one place.

A :class:`ProcessPool` starts its workers on first use; each prepares its
state once, ``initializer(payload)`` (an FMU instance, a record to fit), and
then computes ``function(state, task)`` for the tasks it is sent, one at a
time::

    with ProcessPool(2, FmuRunner, "SteeringPendulum.fmu") as pool:
        for task, result in pool.as_completed(simulate, tasks):
            ...
        figures = pool.map(draw, rows, progress=True)

With ``processes=0`` everything runs in the calling process, in task order,
through the same calls. In one place:

- **progress**: a tqdm bar on stderr (``progress=True``), or the caller's
  (anything with ``update(n)``), counts the finished tasks;
- **Ctrl-C**: the workers ignore SIGINT (a terminal sends it to all of
  them); the caller gets KeyboardInterrupt at once, and leaving the pool
  stops the workers, running tasks included, within a second;
- **errors**: an exception of a task is raised in the caller as itself, with
  the worker's traceback as a note, and stops the pool; a worker that dies
  (a crash of the code it runs) raises :class:`WorkerDied`, naming the task.

Workers are forked where the platform can (the payload is then shared, not
copied through a pipe; code compiled before the pool starts is inherited),
or started fresh (``start="fresh"``: ``python -m phaseplane.process_pool``, a
new interpreter that imports only what the initializer and the function need,
apart from whatever the caller has imported or configured).
"""

import contextlib
import multiprocessing
import multiprocessing.connection
import os
import pickle
import signal
import subprocess
import sys
import traceback

from .errors import WorkerDied

# Seconds a worker is given to leave by itself, then to die of SIGTERM, before SIGKILL.
STOP_TIMEOUT = 0.5


class ProcessPool:
    """Tasks computed in worker processes, or here.

    Parameters
    ----------
    processes : int
        Worker processes (0: run the tasks in this process).
    initializer : callable, optional
        ``initializer(payload)`` gives a worker's state, once per worker
        (default: the payload itself). A state that is a context manager is
        entered for the worker's life (so an FMU instance is freed).
    payload : object, optional
        What the initializer is given: shared by forked workers, pickled for
        fresh ones.
    start : {"fork", "fresh"}
        How workers start: forked from this process (where the platform
        forks; elsewhere fresh), or as fresh interpreters (the initializer,
        payload, functions and tasks then travel pickled).
    """

    def __init__(self, processes, initializer=None, payload=None, start="fork"):
        if not isinstance(processes, int) or processes < 0:
            raise ValueError(f"processes must be a whole number >= 0 (0: in this process), got {processes!r}")
        if start not in ("fork", "fresh"):
            raise ValueError(f"start must be 'fork' or 'fresh', got {start!r}")
        self.processes, self._initializer, self._payload = processes, initializer, payload
        self._fork = start == "fork" and "fork" in multiprocessing.get_all_start_methods()
        self._workers = []
        self._stack = contextlib.ExitStack()  # the in-process state, entered when first needed
        self._state = None
        self._prepared = False

    def __enter__(self):
        return self

    def __exit__(self, kind, error, trace):
        self.close(stop=kind is not None)

    def close(self, stop=True):
        """End the workers (``stop``: at once, running tasks included; else once idle) and the local state."""
        workers, self._workers = self._workers, []
        for worker in workers:
            worker.end(stop)
        self._stack.close()

    # --- running tasks ---------------------------------------------------------

    def map(self, function, tasks, progress=None):
        """``[function(state, task) for task in tasks]``, computed by the workers.

        Parameters
        ----------
        function : callable
            ``function(state, task)``: a module-level function (or a method
            of the state's class) that a worker can import.
        tasks : iterable
            Its second arguments, each pickled to a worker.
        progress : bool or object, optional
            True: a tqdm bar on stderr; an object with ``update(n)``: the
            caller's bar; None or False: none.

        Returns
        -------
        list
            The results, in the order of ``tasks``.
        """
        tasks = list(tasks)
        results = [None] * len(tasks)
        for index, result in self._results(function, tasks, progress):
            results[index] = result
        return results

    def as_completed(self, function, tasks, progress=None):
        """Yield ``(task, function(state, task))`` for each task, in the order they finish (see :meth:`map`)."""
        tasks = list(tasks)
        for index, result in self._results(function, tasks, progress):
            yield tasks[index], result

    def _results(self, function, tasks, progress):
        with _bar(progress, len(tasks)) as bar:
            run = self._here if self.processes == 0 else self._in_workers
            for index, result in run(function, tasks):
                bar.update(1)
                yield index, result

    def _here(self, function, tasks):
        if not self._prepared:
            self._state = _enter(self._stack, self._initializer, self._payload)
            self._prepared = True
        for index, task in enumerate(tasks):
            yield index, function(self._state, task)

    def _in_workers(self, function, tasks):
        if not self._workers:
            self._workers = [_Worker(self._fork, self._initializer, self._payload) for _ in range(self.processes)]
        todo = iter(enumerate(tasks))
        busy = {}  # worker -> the index of the task it runs
        try:
            for worker in self._workers:
                _give(worker, todo, function, busy)
            while busy:
                ready = multiprocessing.connection.wait([w.connection for w in busy] + [w.sentinel for w in busy])
                for worker in [w for w in list(busy) if w.connection in ready or w.sentinel in ready]:
                    index = busy.pop(worker)
                    yield index, worker.result(function, tasks[index], index)
                    _give(worker, todo, function, busy)
        except BaseException:
            # Ctrl-C, an error of a task, a dead worker, or the caller leaving early:
            # the other tasks are not waited for.
            self.close(stop=True)
            raise


def _give(worker, todo, function, busy):
    """Send ``worker`` the next task of ``todo``, if any."""
    item = next(todo, None)
    if item is not None:
        index, task = item
        worker.send(index, function, task)
        busy[worker] = index


class _Worker:
    """One worker process and the pipe to it: forked, or a fresh interpreter."""

    def __init__(self, fork, initializer, payload):
        self.connection, child = multiprocessing.Pipe()
        self._pidfd = None
        if fork:
            self.process = multiprocessing.get_context("fork").Process(
                target=_work, args=(child, initializer, payload), daemon=True)
            self.process.start()
            self.sentinel = self.process.sentinel
        else:
            # Its own session: a terminal's Ctrl-C is for the caller, which stops it.
            self.process = subprocess.Popen([sys.executable, "-m", __name__, str(child.fileno())],
                                            pass_fds=[child.fileno()], start_new_session=True)
            self.sentinel = self._pidfd = os.pidfd_open(self.process.pid)
            self.connection.send((initializer, payload))
        child.close()

    def send(self, index, function, task):
        self.connection.send((index, function, task))

    def result(self, function, task, index):
        """The result the worker sent for ``task``; its exception raised, or WorkerDied."""
        try:
            kind, value = self.connection.recv()
        except (EOFError, OSError):
            raise WorkerDied(f"worker process {self.process.pid} died ({_exit_reason(self._wait(STOP_TIMEOUT))}) "
                             f"running {_name(function)} on task {index}: {_short(task)}") from None
        if kind == "done":
            return value
        error, text = value
        error.add_note(f"(raised in worker process {self.process.pid} by {_name(function)} on task {index}:\n"
                       f"{text})")
        raise error

    def end(self, stop):
        """Let the worker leave when idle (``stop`` False), or stop it now."""
        if not stop:
            with contextlib.suppress(OSError):
                self.connection.send(None)
            self._wait(STOP_TIMEOUT)
        if self._wait(0.0) is None:
            self.process.terminate()
            if self._wait(STOP_TIMEOUT) is None:
                self.process.kill()
        self._wait(None)
        self.connection.close()
        if self._pidfd is not None:
            os.close(self._pidfd)

    def _wait(self, timeout):
        """The exit code once the process has ended, waiting up to ``timeout`` s (None: as long as it takes)."""
        if isinstance(self.process, subprocess.Popen):
            with contextlib.suppress(subprocess.TimeoutExpired):
                self.process.wait(timeout)
            return self.process.returncode
        self.process.join(timeout)
        return self.process.exitcode


def _work(connection, initializer, payload):
    """A worker's life: its state, then the tasks it is sent until None (or the pipe closes)."""
    # Ctrl-C is the caller's to handle: it stops the workers.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    with contextlib.ExitStack() as stack:
        try:
            state = _enter(stack, initializer, payload)
        except Exception as e:
            state, failure = None, e
        else:
            failure = None
        while True:
            try:
                message = connection.recv()
            except (EOFError, OSError):
                return
            if message is None:
                return
            index, function, task = message
            try:
                if failure is not None:
                    raise failure
                result = function(state, task)
                connection.send(("done", result))
            except Exception as e:  # of the task, or a result that cannot be pickled
                connection.send(("failed", (_portable(e), traceback.format_exc())))


def _portable(error):
    """``error`` if the caller can unpickle it, else a RuntimeError of its type and text."""
    try:
        pickle.loads(pickle.dumps(error))
    except Exception:
        return RuntimeError(f"{type(error).__name__}: {error}")
    return error


def _enter(stack, initializer, payload):
    """The state of ``initializer(payload)`` (or the payload), entered on ``stack`` if it is a context manager."""
    state = payload if initializer is None else initializer(payload)
    if hasattr(state, "__enter__") and hasattr(state, "__exit__"):
        return stack.enter_context(state)
    return state


@contextlib.contextmanager
def _bar(progress, total):
    """A progress bar: tqdm's on stderr (``progress=True``), the caller's, or one that shows nothing."""
    if progress is True:
        from tqdm import tqdm

        with tqdm(total=total, file=sys.stderr, unit="task") as bar:
            yield bar
    elif progress:
        yield progress
    else:
        yield _NoBar()


class _NoBar:
    def update(self, n):
        pass


def _exit_reason(code):
    if code is not None and code < 0:
        return f"signal {signal.Signals(-code).name}"
    return f"exit code {code}"


def _name(function):
    return getattr(function, "__qualname__", repr(function))


def _short(task, limit=200):
    text = repr(task)
    return text if len(text) <= limit else text[:limit] + "..."


if __name__ == "__main__":  # a fresh worker: the pipe's file descriptor is the argument
    _pipe = multiprocessing.connection.Connection(int(sys.argv[1]))
    _work(_pipe, *_pipe.recv())
