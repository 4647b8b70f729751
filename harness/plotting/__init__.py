"""Figures over the analyses: the paper's phase-plane figures, the studies' plots, an identification's fit.

Every figure is a :class:`matplotlib.figure.Figure` written to a file; no
pyplot, so importing or using these changes no matplotlib backend or state.
"""
