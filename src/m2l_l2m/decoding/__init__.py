"""Decoding: beam search over a model's step function."""
