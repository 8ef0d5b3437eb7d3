"""Files: all-or-nothing writing, the paper's case files, the comparison report."""
