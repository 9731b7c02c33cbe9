# The KIT Motion-Language Dataset: the extracted release folder or the zip itself.
#   m2l-train data=kitml data.path=/data/2016-10-10.zip
defaults:
  - _common
  - _self_

source: kitml
path: ???            # required: folder or zip of a KIT-ML release
preset: null
seed: 0
