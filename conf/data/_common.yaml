# Every knob of the data pipeline (paper section 3 and 5.1); shared by data=synthetic and data=kitml.
_target_: m2l_l2m.data.datamodule.MotionLanguageDataModule
_convert_: all                     # plain lists and dicts, so checkpoints hold no OmegaConf objects
data_root: ${paths.data_dir}       # where generated corpora live
cache_dir: ${paths.cache_dir}      # preprocessed tensors, one file per data-config hash; null: no cache
# filter (paper: drop motions of 30 s or more and motions without annotations)
max_duration: 30.0
min_annotations: 1
# split by motion (paper: 0.8/0.1/0.1, random); split_ids: a folder of published train/val/test ID lists
split_fractions: [0.8, 0.1, 0.1]
split_seed: 0
split_ids: null
# text
min_word_count: 1                  # rarer training words become UNK
on_error: raise                    # raise | skip (skip, count and list bad records)
# motion: 100 Hz -> 10 Hz; training uses every offset, evaluation one
downsample_factor: 10
train_offsets: null                # null: all of 0..9
eval_offset: 0
root_features: false               # true: + root velocity in the body frame and yaw rate (4 columns, not in the paper)
mirror_augment: false              # true: training also sees each annotation's mirror image (left <-> right; not in the paper)
repeat_steps: 1                    # > 1: each training motion of several steps (the synthetic _steps corpora) that many times per epoch
step_clauses: false                # true: training also sees each step of those motions with the clause of its caption that names it (the token model)
pad_to: batch                      # batch | dataset (the paper: the corpus's longest, 300 steps) | N
# loaders
batch_size: 128
eval_batch_size: null              # null: batch_size
num_workers: 0
bucket_by_length: false            # batches of similar motion length, less padding work
shuffle_seed: 0
val_views: [annotations, motions]   # validation loaders: losses on each annotation, decoding on each motion
