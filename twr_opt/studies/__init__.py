"""Studies over designs and motions: the figures of merit (``metrics``), the layout comparison,
the optimal profiles per layout and inclination, a serial design sweep, a time-energy Pareto front.

Builds on ``model``, ``path``, ``paper`` and ``ocp``.
"""

__all__ = []
