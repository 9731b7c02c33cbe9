# The default callbacks plus early stopping on the checkpoint's metric: callbacks=early_stop
# (e.g. with callbacks.model_checkpoint.monitor=val/bleu_rank1 callbacks.model_checkpoint.mode=max,
# which needs BLEU every epoch: model.bleu_every_n_epochs=1).
defaults:
  - default
  - _self_
early_stopping:
  _target_: lightning.pytorch.callbacks.EarlyStopping
  monitor: ${callbacks.model_checkpoint.monitor}
  mode: ${callbacks.model_checkpoint.mode}
  patience: 3
