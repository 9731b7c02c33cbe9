# Language to motion over motion tokens: the paper's sentence encoder, a discrete decoder over the
# tokenizer's codes (models/l2m_tokens.py).
name: l2m_tokens
optimized_metric: val/loss
