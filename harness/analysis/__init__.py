"""Phase-plane analyses: plain functions, arrays in, numbers out, for simulated and measured records alike.

- :mod:`.phase_portrait`: (alpha, alpha_dot) of a record;
- :mod:`.lissajous`: alpha against M_w, loop area, the eq.-13 ellipse;
- :mod:`.poincare`: stroboscopic maps and their period;
- :mod:`.harmonics`: harmonic content, THD, spectrum;
- :mod:`.chaos`: the 0-1 test;
- :mod:`.linear_model`: the linear model's response, eq. (17);
- :mod:`.readings`: all readings of one forced record (:func:`analyze`);
- :mod:`.experiment`: a simulated record against its model (energy balance, resting band).
"""
