"""Data: MMM motion files, KIT-ML releases, the synthetic corpus, preprocessing and the DataModule.

Nothing in this package imports a model.
"""

from m2l_l2m.data.errors import DataFormatError, MissingPartnerError

__all__ = ["DataFormatError", "MissingPartnerError"]
