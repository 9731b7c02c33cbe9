"""Measuring speed against the machine: FLOP counts of what ran and the matmul peak."""
