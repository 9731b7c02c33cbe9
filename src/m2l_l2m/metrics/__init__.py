"""Metrics: corpus BLEU per hypothesis rank, baselines. They take strings, not models."""
