"""Ctrl-C held over the code that must not be cut in the middle.

:func:`deferred_interrupt` notes a SIGINT instead of raising it, and raises
KeyboardInterrupt once the block is left. The FMU driver holds it over its
FMI calls (the FMU's code may be Python running in this very interpreter:
a KeyboardInterrupt raised inside it would fail the call and leave the
instance in error, a run then reported as failed); the process pool holds
it while it stops its workers, so that a second Ctrl-C during that cleanup
leaves no worker behind and no traceback.
"""

import contextlib
import signal
import threading


@contextlib.contextmanager
def deferred_interrupt():
    """Inside the block Ctrl-C (SIGINT) is noted, not raised; KeyboardInterrupt follows when it ends.

    The signal is noted in the list the block gets, which a loop (of FMI
    calls, say) checks between two of its calls to stop early, and raised
    once the block is left. Only in the main thread and when SIGINT has
    Python's default handler: elsewhere (a nested block, a thread, a handler
    of the caller's) nothing changes.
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
