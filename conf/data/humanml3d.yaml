# Motions and captions in the HumanML3D layout (Guo et al. 2022; KIT-ML as most researchers hold it):
#   m2l-train data=humanml3d data.path=/data/KIT-ML    (new_joint_vecs/, texts/, train.txt, Mean.npy, ...)
# The motion width is what the files hold (251 features for KIT-ML); z-scores use the folder's
# Mean.npy/Std.npy and the split its train/val/test.txt (docs/data.md "The HumanML3D layout").
defaults:
  - _common
  - _self_

source: humanml3d
path: ???            # required: the folder
preset: null
seed: 0
frame_rate: null     # null: 12.5 Hz for 251 features (KIT-ML), 20 Hz for 263 (HumanML3D)
downsample_factor: 1 # KIT-ML's 12.5 Hz is already near the paper's 10 Hz
