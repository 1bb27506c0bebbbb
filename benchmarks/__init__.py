"""Side-by-side speed comparisons for vecmech (``python -m benchmarks``)."""
