"""Runs: scenarios (``scenarios/``, one world per file), trials, reports, sweeps, where trials
run (``pool``), output folders, experiment files and the shipped trees. The top layer of the
library: imports every layer below it.
"""
