# Language to motion: write motions for sentences.
name: l2m
optimized_metric: val/loss
