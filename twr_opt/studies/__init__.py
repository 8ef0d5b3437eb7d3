"""Studies over designs and motions: the layout comparison, serial design sweeps, Pareto fronts.

Builds on ``model``, ``path``, ``paper`` and ``ocp``.
"""
