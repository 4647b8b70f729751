"""Harness of the steering-pendulum FMU: driver and phase-plane analyses."""
