# Several GPUs (and nodes). Lightning starts one process per device by re-running the command;
# that works for single runs, and on SLURM (hydra/launcher=submitit_slurm with
# hydra.launcher.tasks_per_node = trainer.devices) where SLURM starts the processes. It does not
# work inside a local multirun (Lightning's bug report #11300): m2l-train refuses that combination and
# points to trainer=ddp_spawn_gpu or a submitit launcher.
defaults:
  - default
accelerator: gpu
strategy: ddp
devices: -1              # every visible GPU
num_nodes: 1
sync_batchnorm: false    # the models have no batch norm
