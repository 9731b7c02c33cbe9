# m2l-train: the primary config. Compose with overrides, e.g.
#   m2l-train experiment=synthetic_m2l
#   m2l-train experiment=paper_m2l data.path=/data/2016-10-10.zip
#   m2l-train experiment=smoke logger=csv trainer.max_epochs=3
defaults:
  - _self_
  - task: m2l            # m2l (motion to language) | l2m (language to motion)
  - data: synthetic
  - model: ${task}       # the direction's model and module
  - trainer: default
  - callbacks: default
  - logger: wandb        # wandb (offline) | csv | none
  - paths: default
  - experiment: null
  - hparams_search: null   # paper_grid | optuna: a multirun over the paper's hyperparameters
  - optional search_space: ${hparams_search}_${task}   # the chosen search's axes for this task

seed: 42
ckpt_path: null          # a checkpoint to resume from; `last`: this run's or the newest of this task
optimized_metric: ${task.optimized_metric}   # returned to sweepers

roundtrip:               # language to motion: describe generated motions with a frozen m2l checkpoint
  m2l_ckpt: null         # a motion-to-language checkpoint (or null: no round trip while training)
  every_n_epochs: 1
  max_sentences: 64      # validation sentences per round trip (null: all)

hydra:
  run:
    dir: ${paths.output_root}/train/${task.name}/runs/${now:%Y-%m-%d_%H-%M-%S.%f}
  sweep:
    dir: ${paths.output_root}/train/${task.name}/multiruns/${now:%Y-%m-%d_%H-%M-%S.%f}
    subdir: ${hydra.job.num}
  job:
    chdir: false
