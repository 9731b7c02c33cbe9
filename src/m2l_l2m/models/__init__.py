"""Models: plain torch.nn modules (no Lightning)."""
