"""The FMI side of the harness: building the FMU, driving it through fmpy, running it in a fresh process."""
