# Several GPUs with spawned processes: slower to start than `ddp`, but safe in a local multirun.
defaults:
  - ddp
strategy: ddp_spawn
