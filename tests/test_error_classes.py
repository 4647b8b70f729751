"""The package's errors: one module, exported by the API, each the built-in kind a caller may already catch."""

import phaseplane as pp
from phaseplane import errors

KINDS = {"ParameterError": ValueError, "StepError": RuntimeError, "FmuError": RuntimeError,
         "FmuFileError": ValueError, "WorkerDied": ChildProcessError, "StoreInUse": ValueError,
         "UsageError": ValueError}


def test_every_error_is_exported_documented_and_of_its_kind():
    assert set(errors.__all__) == set(KINDS)
    for name, kind in KINDS.items():
        error = getattr(pp, name)
        assert error is getattr(errors, name) and name in pp.__all__
        assert issubclass(error, kind) and error.__doc__, name


def test_the_modules_that_raise_them_raise_these_classes():
    from phaseplane.fmi.driver import FmuError, FmuFileError
    from phaseplane.model.parameters import ParameterError
    from phaseplane.process_pool import WorkerDied
    from phaseplane.studies.sweep import StoreInUse

    assert (FmuError, FmuFileError, WorkerDied, StoreInUse, ParameterError) == \
           (pp.FmuError, pp.FmuFileError, pp.WorkerDied, pp.StoreInUse, pp.ParameterError)
