"""The Dask worker plugin of :mod:`harness.sweep`, apart so that only Dask runs import distributed."""

from distributed import WorkerPlugin

from .sweep import close_runners


class CloseRunners(WorkerPlugin):
    """Close the worker's cached FMU instances (and delete their extracted files) when it shuts down."""

    name = "harness-close-runners"

    def teardown(self, worker):
        close_runners()
