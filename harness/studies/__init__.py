"""Studies of many runs: sweeps, frequency responses, orbit diagrams (on Dask), the paper's
experiment set, and the regression check against reference results."""
