"""One FMU instance per FMU file and process, kept between the runs of a study.

Loading an FMU (unzip, load the binary, instantiate) costs far more than a
short run; a Dask worker, or this process when serial, therefore keeps one
:class:`~phaseplane.fmi.driver.FmuRunner` per FMU and resets it between runs.
"""

from ..fmi.driver import FmuRunner

_RUNNERS = {}  # FMU path -> FmuRunner of this process (a Dask worker, or the client when serial)


def cached_runner(fmu_path):
    """This process's FmuRunner on ``fmu_path``, made on first use and reused (reset per run)."""
    fmu_path = str(fmu_path)
    if fmu_path not in _RUNNERS:
        _RUNNERS[fmu_path] = FmuRunner(fmu_path)
    return _RUNNERS[fmu_path]


def close_runners():
    """Close every cached FmuRunner of this process (frees the instances, deletes extracted files)."""
    while _RUNNERS:
        _RUNNERS.popitem()[1].close()


def discard_runner(fmu_path):
    """Close and forget this process's runner on ``fmu_path``: the next run gets a new instance."""
    runner = _RUNNERS.pop(str(fmu_path), None)
    if runner is not None:
        runner.close()
