# @package _global_
# Optuna (TPE) over the paper's table-1 hyperparameters of the chosen task (its ranges:
# search_space/optuna_<task>.yaml). Maximises validation BLEU rank 1 for motion to language and
# minimises the validation loss for language to motion; another metric: optimized_metric=val/loss
# (the direction follows: losses down, BLEU up).
#   m2l-train hparams_search=optuna experiment=synthetic_m2l hydra.sweeper.n_trials=20
# In-memory study: nothing to set up; for a study that outlives the sweep, give a storage, e.g.
# hydra.sweeper.storage=sqlite:///outputs/optuna.db. A failed trial is recorded as failed (its folder's
# metrics.json holds the error) and the study goes on. The best parameters land in <sweep dir>/optimization_results.yaml.
defaults:
  - override /hydra/sweeper: optuna

hydra:
  mode: MULTIRUN
  sweeper:
    storage: null
    study_name: ${task.name}
    n_jobs: 1
    direction: ${direction_of:${optimized_metric}}
    n_trials: 4
    max_failure_rate: 1.0    # a failed trial is marked failed and the study goes on
    sampler:
      _target_: optuna.samplers.TPESampler
      seed: ${seed}
      n_startup_trials: 2
