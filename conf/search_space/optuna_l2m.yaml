# @package _global_
# Search ranges of hparams_search=optuna for language to motion, around the paper's table 1.
# Replace one on the command line as a sweep: 'model.net.components=choice(10,20)'; pin one: model.net.components=20.
hydra:
  sweeper:
    params:
      model.net.encoder_layers: choice(1, 2, 3)
      model.net.encoder_units: choice(32, 64, 128)
      model.net.decoder_layers: choice(2, 3, 4)
      model.net.decoder_units: choice(128, 256, 400)
      model.net.embedding_size: choice(32, 64, 128)
      model.net.dropout: interval(0.0, 0.3)
      model.optim.lr: tag(log, interval(1e-4, 1e-2))
      data.batch_size: choice(32, 64, 128)
      trainer.gradient_clip_val: choice(10, 25, 50)
      model.net.components: choice(10, 20, 30)
