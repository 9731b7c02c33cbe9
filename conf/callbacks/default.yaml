# The best checkpoint by validation loss (always logged), and last.ckpt after every epoch for
# resuming. Two callbacks on purpose: Lightning's `save_last=True` rewrites last.ckpt only in an
# epoch that also saved a top-k checkpoint, so a resumed run would lose the epochs since the best.
model_checkpoint:
  _target_: lightning.pytorch.callbacks.ModelCheckpoint
  dirpath: ${paths.output_dir}/checkpoints
  filename: "epoch_{epoch:03d}"
  monitor: val/loss
  mode: min
  save_top_k: 1
  save_last: false
  auto_insert_metric_name: false
last_checkpoint:
  _target_: lightning.pytorch.callbacks.ModelCheckpoint
  dirpath: ${paths.output_dir}/checkpoints
  filename: last
  monitor: null
  save_top_k: 1
  enable_version_counter: false
lr_monitor:                # needs a logger: m2l-train leaves it out with logger=none
  _target_: lightning.pytorch.callbacks.LearningRateMonitor
  logging_interval: epoch
progress_bar:
  _target_: lightning.pytorch.callbacks.RichProgressBar
history:                   # history.json every epoch, curves.png at the end (and to wandb)
  _target_: m2l_l2m.lit.callbacks.MetricHistory
  dirpath: ${paths.output_dir}
generated_motions:         # language to motion only: ranked generated trajectories vs the recording
  _target_: m2l_l2m.lit.callbacks.GeneratedMotionPlots
  dirpath: ${paths.output_dir}
  every_n_epochs: null     # null: as often as the round trip (roundtrip.every_n_epochs)
  sentences: 2
tsne:                      # at the end: t-SNE of the validation context vectors, analysis/*.png
  _target_: m2l_l2m.lit.callbacks.ContextVectorTsne
  dirpath: ${paths.output_dir}
  split: val
