"""Experiments on the paper's three claims and beyond: sweeps, Monte Carlo, studies, report.

Everything runs through runner.run_all (a process pool); figures live in figures.py, the
only module here that imports matplotlib.
"""
