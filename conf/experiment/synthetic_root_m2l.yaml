# @package _global_
# Motion to language that names what the motion is: `synthetic_m2l` with the root block
# (velocity in the body's frame and yaw rate: the direction the paper's 45 features do not always
# carry) and dropout 0.6 (docs/experiments.md "Direction: generator version 3 and the root block"). `make train`
# trains it beside `synthetic_m2l`, which stays the round trip's judge: language to motion does not
# generate the root block well yet, and a judge may only read what the generator writes.
defaults:
  - synthetic_m2l

data:
  root_features: true
trainer:
  max_epochs: 6             # epochs 0-5: its validation loss is lowest at epoch 5 of 0-7 (dropout 0.6), then rises; 8 -> 6 keeps that checkpoint
model:
  net:
    dropout: 0.6
