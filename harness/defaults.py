"""The defaults the library's functions and the ``phaseplane`` commands share.

One value, one place: a function's signature and its command's option both
read the constant here, and ``tests/cli/test_defaults.py`` checks that each
command's argparse defaults equal its function's. Standard library only, so
that ``phaseplane --help`` shows them without importing numpy.

Where a command and its function differ on purpose, the README says so
(``run`` against :func:`phaseplane.simulate`; the ranges ``freqresp`` and
``orbit`` take besides lists).
"""

# --- reading a record (analyze, and every study's run) --------------------------------
# Largest period the Poincaré-map reading reports as period-N.
MAX_PERIOD = 16
# Harmonics of omega read (THD counts them; a period needs more than twice as many samples).
N_HARMONICS = 10

# --- one run of a study (RunSettings) ---------------------------------------------------
# Transient left out, s: lets Table 1's free motion (decay rate mu/(2J) = 0.5 1/s) fall by e^-20.
T_TRANSIENT = 40.0
# Steady forcing periods simulated and read after the transient.
PERIODS = 20
# Communication steps per forcing period.
STEPS_PER_PERIOD = 64
# Seed of the measurement noise.
SEED = 0

# --- frequency_response / phaseplane freqresp -----------------------------------------
# Log-spaced forcing frequencies, rad/s (Table 1's omega_0 = 14.1 rad/s in the middle), and amplitudes, N.m.
OMEGA_MIN, OMEGA_MAX, N_OMEGA = 2.0, 40.0, 40
AMPLITUDES = (0.5, 1.0, 2.0)

# --- orbit_diagram / phaseplane orbit -------------------------------------------------
ORBIT_PARAMETER = "omega"
DIRECTION = "both"
# Forcing phase omega*t + phi of the map instants, rad.
STROBE_PHASE = 0.0
# Values of a --start/--stop range (the command's; the function takes the values themselves).
ORBIT_NUM = 50

# --- regress / phaseplane regress ---------------------------------------------------------
# Largest absolute error per sample: the same machine and libm give the same bits; 1e-9 leaves room
# for another libm or numpy, far below any change of the model.
MAX_ERROR = 1e-9

# --- phaseplane run (its own grid: simulate's is the FMU's DefaultExperiment) ---------
# Samples per forcing period (a whole fraction: the stroboscopic instants fall on samples); periods run
# (10 for a transient, 100 read: what the 0-1 test needs); periods its figure shows.
RUN_STEPS_PER_PERIOD = 256
RUN_PERIODS = 110
RUN_SHOWN_PERIODS = 5

# --- diagnose / phaseplane diagnose --------------------------------------------------------
# Seconds the fits of one record may take: a user waits a minute at most, imports and reading included.
DIAGNOSE_TIME_LIMIT = 40.0
