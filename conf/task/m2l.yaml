# Motion to language: describe motions with words.
name: m2l
optimized_metric: val/bleu_rank1
