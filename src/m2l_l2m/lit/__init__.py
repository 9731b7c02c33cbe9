"""LightningModules: steps, optimisers, validation decoding. Models stay plain torch.nn."""
