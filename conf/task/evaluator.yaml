# The text-motion evaluator of the field's protocol (models/evaluator.py): a judge trained once per
# corpus on recorded pairs; m2l-eval protocol.evaluator=<its run> scores language-to-motion models.
name: evaluator
optimized_metric: val/r_precision_top3
