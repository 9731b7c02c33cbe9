# Everything generated goes below outputs/ (git-ignored). Relative to the working directory,
# which Hydra leaves unchanged (version_base 1.3).
root_dir: ${oc.env:M2L_ROOT,.}
output_root: ${paths.root_dir}/outputs
data_dir: ${paths.output_root}/data
cache_dir: ${paths.output_root}/cache
output_dir: ${hydra:runtime.output_dir}   # this run's folder
