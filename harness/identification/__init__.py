"""Identification of the model from a measured record of moment and angle.

:func:`~phaseplane.identification.estimate.identify` estimates J, mu, k,
alpha_0, M_TK0 and M_TS0 (and the initial state) by fitting simulations of
the model (:mod:`~phaseplane.identification.simulator`, the FMU's exact solver
compiled by :mod:`~phaseplane.identification.compiled`) to the angle;
:func:`~phaseplane.identification.diagnose.diagnose` tells from the fits of
four nested models whether the record shows freeplay and dry friction;
:func:`~phaseplane.identification.design.design_input` makes a test input that
lets every parameter leave its mark.
"""
