defaults:
  - default
accelerator: gpu
devices: 1
# 32-true (the default) or bf16-mixed: autocast to bfloat16 (Ampere and later). Both directions train
# with finite losses under bf16 autocast (checked on the CPU: tests/cli/test_train_eval.py
# ::test_bf16_autocast_trains_both_directions_with_finite_losses); the mixture-density head's
# log-sum-exp and losses run in float32 under autocast either way.
precision: 32-true
