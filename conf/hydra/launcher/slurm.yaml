# SLURM through submitit, with defaults for one-GPU jobs: hydra/launcher=slurm (the plugin's own
# submitit_slurm works too, with its defaults). Each job of the sweep becomes one SLURM job (an
# array of them); logs and pickles land in <sweep dir>/.submitit/<job id>.
#   m2l-train -m hparams_search=paper_grid experiment=paper_m2l data.path=... hydra/launcher=slurm \
#     hydra.launcher.partition=gpu hydra.launcher.account=myproject
# DDP over G GPUs of a node: SLURM starts the G processes, so Lightning does not re-launch (safe
# in a multirun): trainer=ddp trainer.devices=G hydra.launcher.gpus_per_node=G hydra.launcher.tasks_per_node=G
defaults:
  - submitit_slurm

partition: null            # your cluster's GPU partition (null: the cluster's default)
account: null
qos: null
timeout_min: 720           # 12 h: 100 paper epochs of either model on one modern GPU, with margin
nodes: 1
gpus_per_node: 1
tasks_per_node: 1          # = trainer.devices for DDP
cpus_per_task: 8           # data loading (data.num_workers) and the CPU side of beam search
mem_gb: 32
array_parallelism: 16      # jobs of one sweep running at once
setup:                     # shell lines run before each job, e.g. activating the environment
  - export WANDB_MODE=offline
additional_parameters: {}
