"""Options measured without a gain leave the code; a checkpoint written before holds each at the
value at which it did nothing and still loads. docs/models.md, "Retired options", keeps each one's
row and the last commit that has it."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from m2l_l2m.errors import ConfigError

RETIRED_IN = "91665c1"
"""The last commit that has the tokenizer's and the token model's retired options."""


def drop_retired(options: Mapping[str, Any], retired: Mapping[str, Any], prefix: str, commit: str) -> dict[str, Any]:
    """``options`` without the ``retired`` keys that hold their neutral value (an empty or false
    value where the neutral one is empty or false too).

    :param retired: {option: the value at which it did nothing}; :param prefix: the option's
        configuration path (``"model.net."``), for the error; :param commit: the last commit that has them.
    :raises ConfigError: naming a retired option set to anything else.
    """
    kept = dict(options)
    for key in [k for k in kept if k in retired]:
        value, neutral = kept.pop(key), retired[key]
        if value != neutral and not (not value and not neutral):
            raise ConfigError(f"{prefix}{key}={value!r} is retired (measured without a gain: docs/models.md, "
                              f"\"Retired options\"); the last commit that has it is {commit}")  # fmt: skip
    return kept
