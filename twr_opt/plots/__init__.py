"""Figures (matplotlib ``Figure`` objects on the Agg canvas, no pyplot, no global state).

Each module plots what it is given and computes nothing of its own.
"""

__all__ = []  # the figures live in the modules: paper, claims, comparison, optimal, ...
