"""m2l_l2m: a bidirectional mapping between human whole-body motion and natural language.

After Plappert, Mandery and Asfour, "Learning a bidirectional mapping between human whole-body motion
and natural language using deep recurrent neural networks".
"""

__version__ = "0.1.0"
