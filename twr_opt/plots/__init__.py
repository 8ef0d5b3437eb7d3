"""Figures (matplotlib ``Figure`` objects on the Agg canvas, no pyplot, no global state).

Each module plots what it is given and computes nothing of its own.
"""
