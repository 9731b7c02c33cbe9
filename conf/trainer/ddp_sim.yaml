# DDP simulated on the CPU: two spawned processes talking over gloo. For checking distributed code
# paths on a laptop or in CI (spawned, so it works in a multirun too); not faster than one process.
defaults:
  - default
accelerator: cpu
strategy: ddp_spawn
devices: 2
num_nodes: 1
