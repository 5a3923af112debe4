"""Statistics and theory: detection curves, error statistics, comparisons against truth."""
