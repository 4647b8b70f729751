"""Torsional pendulum of a motorcycle steering system with freeplay and
stick-slip friction (Zardecki and Debowski 2017, eq. 14).

Standard library only: this package runs inside whatever Python an FMI host
has. The FMI binding lives in ``fmi2slave.py`` and is the only module that
imports pythonfmu.
"""
