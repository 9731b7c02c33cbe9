# The motion tokenizer: a VQ-VAE that turns motions into codes and back (models/tokenizer.py).
name: tokenizer
optimized_metric: val/loss
