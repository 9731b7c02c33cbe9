# @package _global_
# Search ranges of hparams_search=optuna for motion to language, around the paper's table 1.
# Replace one on the command line as a sweep: 'model.net.dropout=interval(0.3,0.5)'; pin one: model.net.dropout=0.4.
hydra:
  sweeper:
    params:
      model.net.encoder_layers: choice(1, 2, 3)
      model.net.encoder_units: choice(32, 64, 128)
      model.net.decoder_layers: choice(1, 2, 3)
      model.net.decoder_units: choice(64, 128, 256)
      model.net.embedding_size: choice(32, 64, 128)
      model.net.dropout: interval(0.0, 0.6)
      model.optim.lr: tag(log, interval(1e-4, 1e-2))
      data.batch_size: choice(32, 64, 128)
      trainer.gradient_clip_val: choice(0, 5, 25)   # 0: no clipping (the paper)
