# No logger (use callbacks=no_logger too: the learning-rate monitor needs one).
