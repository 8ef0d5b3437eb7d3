"""Files: all-or-nothing writing (``atomic``), the shared records (``records``), the text tables
(``tables``), the paper's case files, the optimal profiles' files and the comparison report."""

__all__ = []
