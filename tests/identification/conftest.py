"""The compiled solver, loaded when the tests are collected, before any test loads an FMU.

pythonfmu's binary releases a freed PyState at process exit; whether that
corrupts the heap depends on what else frees memory then. With numba's LLVM
loaded before the FMU's binary its exit-time destructors run after
pythonfmu's, and the test process exits cleanly (30 of 30 runs, against 3
aborts in 10 the other way round).
"""

from phaseplane.identification.compiled import solver

solver()
