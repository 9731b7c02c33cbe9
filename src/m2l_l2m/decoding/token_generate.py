"""Motion tokens for sentences: the generation settings of the token model (one validated config,
saved with the weights) and the search that carries them out."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from typing import Any

import torch

from m2l_l2m.data.text import EOS_ID, PAD_ID, SOS_ID
from m2l_l2m.decoding.beam import BeamResult, beam_search
from m2l_l2m.decoding.token_sampling import sample_search
from m2l_l2m.models.l2m_tokens import TokenLanguageToMotion
from m2l_l2m.models.m2l import reorder_state

STRATEGIES = ("beam", "sample")
ENDS = ("eos", "duration")


@dataclass(frozen=True)
class TokenGenerationConfig:
    """How the token model writes W motions for a sentence (``model.generation``).

    :ivar strategy: ``beam`` (the W most likely token sequences, exact log probabilities, as motion
        to language decodes) or ``sample`` (W top-k / nucleus samples, ranked by log probability).
    :ivar max_length: tokens, EOS included (a token is ``stride`` frames of 10 Hz).
    :ivar min_length: tokens before EOS may end a motion.
    :ivar end: ``eos`` (a motion ends where the model writes EOS) or ``duration`` (with a duration
        head: EOS is refused before ``1 - duration_slack`` times the predicted count of codes and
        forced at ``1 + duration_slack`` times it).
    """

    strategy: str = "sample"
    width: int = 5
    max_length: int = 80
    min_length: int = 2
    temperature: float = 1.0
    top_k: int = 0
    top_p: float = 0.9
    seed: int = 0
    length_penalty: float = 0.0
    end: str = "duration"
    duration_slack: float = 0.15

    def __post_init__(self) -> None:
        if self.end not in ENDS:
            raise ValueError(f"model.generation.end must be one of {', '.join(ENDS)}, got {self.end!r}")
        if not 0.0 <= self.duration_slack < 1.0:
            raise ValueError(f"model.generation.duration_slack must be in [0, 1), got {self.duration_slack!r}")
        if self.strategy not in STRATEGIES:
            raise ValueError(f"model.generation.strategy must be one of {', '.join(STRATEGIES)}, got {self.strategy!r}")
        for name, low in (("width", 1), ("max_length", 1), ("min_length", 0), ("top_k", 0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ValueError(f"model.generation.{name} must be an integer >= {low}, got {value!r}")
        if not self.temperature > 0:
            raise ValueError(f"model.generation.temperature must be > 0, got {self.temperature!r}")
        if not 0.0 < self.top_p <= 1.0:
            raise ValueError(f"model.generation.top_p must be in (0, 1], got {self.top_p!r}")
        if self.min_length >= self.max_length:
            raise ValueError(f"model.generation.min_length ({self.min_length}) must be below max_length "
                             f"({self.max_length})")  # fmt: skip

    @classmethod
    def from_dict(cls, values: Mapping[str, Any] | None) -> TokenGenerationConfig:
        """From a config mapping; None values are left at their defaults.

        :raises ValueError: naming an unknown key or a bad value.
        """
        values = {k: v for k, v in (values or {}).items() if v is not None}
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(f"unknown model.generation key(s) {', '.join(unknown)}; known: {', '.join(sorted(known))}")
        return cls(**values)

    def replace(self, **overrides: Any) -> TokenGenerationConfig:
        """A copy with ``overrides`` (None values ignored), validated again."""
        return TokenGenerationConfig.from_dict(
            {**asdict(self), **{k: v for k, v in overrides.items() if v is not None}}
        )

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@torch.no_grad()
def search_tokens(
    model: TokenLanguageToMotion, words: torch.Tensor, word_lengths: torch.Tensor, cfg: TokenGenerationConfig
) -> tuple[BeamResult, torch.Tensor | None]:
    """W token sequences for each of B sentences [B, L] with lengths [B], best first, and the
    sentences' predicted postures [B, F] (None without a posture head).

    :raises ValueError: for ``end=duration`` with a model that has no duration head.
    """
    state, context = model.initial_state(words, word_lengths)
    posture, log_count = model.predict(context)
    min_length, stop_at = cfg.min_length, None
    if cfg.end == "duration":
        if log_count is None:
            raise ValueError("model.generation.end=duration needs a model with a duration head (net.duration_head)")
        codes = log_count.exp()
        min_length = torch.clamp((codes * (1 - cfg.duration_slack)).floor().long(), min=cfg.min_length)
        stop_at = torch.clamp((codes * (1 + cfg.duration_slack)).ceil().long(), max=cfg.max_length - 1)
        stop_at = torch.maximum(stop_at, min_length)
    args = (model.step, reorder_state, state, words.shape[0], cfg.width, cfg.max_length, SOS_ID, EOS_ID, PAD_ID)
    if cfg.strategy == "beam":
        return beam_search(*args, cfg.length_penalty, min_length=min_length, stop_at=stop_at), posture
    result = sample_search(*args, temperature=cfg.temperature, top_k=cfg.top_k, top_p=cfg.top_p, seed=cfg.seed,
                           length_penalty=cfg.length_penalty, min_length=min_length, stop_at=stop_at)  # fmt: skip
    return result, posture
