# Offline by default: runs land in <run dir>/wandb/offline-run-*; upload later with `wandb sync <dir>`.
wandb:
  _target_: lightning.pytorch.loggers.WandbLogger
  save_dir: ${paths.output_dir}
  offline: true
  project: m2l_l2m
  name: ${task.name}
  log_model: false
