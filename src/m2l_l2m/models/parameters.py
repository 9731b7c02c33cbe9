"""Counting a model's parameters (what the parameter reports of every model are made of)."""

from __future__ import annotations

from torch import nn


def parameter_count(module: nn.Module, trainable_only: bool = False) -> int:
    """The number of values in ``module``'s parameters (buffers, such as an EMA codebook, are not
    parameters); ``trainable_only``: those that take gradients."""
    return sum(p.numel() for p in module.parameters() if p.requires_grad or not trainable_only)
