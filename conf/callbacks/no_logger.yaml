defaults:
  - default
  - _self_
lr_monitor: null
