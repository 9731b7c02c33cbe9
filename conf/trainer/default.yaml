_target_: lightning.pytorch.Trainer
default_root_dir: ${paths.output_dir}
max_epochs: 100
accelerator: auto
devices: 1
precision: 32-true
check_val_every_n_epoch: 1
gradient_clip_val: null    # the paper: no clipping for motion to language, 25 for language to motion
gradient_clip_algorithm: norm
log_every_n_steps: 10
num_sanity_val_steps: 1
deterministic: false
# The DataModule shards its loaders between ranks itself: Lightning's sampler would repeat
# validation motions to even out the shards, and a repeated motion counts twice in corpus BLEU.
use_distributed_sampler: false
