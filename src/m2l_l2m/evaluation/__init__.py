"""Evaluating trained checkpoints (what ``m2l-eval`` runs): one module per kind of checkpoint, the
field's protocol and the report tables."""
