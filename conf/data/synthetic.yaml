# The embedded synthetic corpus (KIT-ML layout), generated on first use under ${paths.data_dir}.
defaults:
  - _common
  - _self_

source: synthetic
path: null          # unused: the corpus is generated under data_root
preset: small        # tiny (CI, ~60 motions) | small (make train) | kit (size of release 2016-10-10); tiny_steps, small_steps, kit_steps: the same with 30 % motions of several steps
seed: 0              # the corpus's seed (data.split_seed seeds the split)
