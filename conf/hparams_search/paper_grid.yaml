# @package _global_
# A basic-sweeper grid over the paper's table 1 for the chosen task (its axes: search_space/paper_grid_<task>.yaml):
#   m2l-train hparams_search=paper_grid experiment=synthetic_m2l                  (dropout x lr: 9 jobs)
#   m2l-train hparams_search=paper_grid experiment=synthetic_m2l "grid.axes=[decoder_units,dropout]"
# Every job is a folder of the multirun (outputs/train/<task>/multiruns/<time>/<job>);
# `m2l sweep summary <that folder>` tabulates and plots them.
hydra:
  mode: MULTIRUN
