"""Motion tokens for sentences: the search that carries out the token model's generation settings
(:class:`~m2l_l2m.decoding.config.TokenGenerationConfig`)."""

from __future__ import annotations

import torch

from m2l_l2m.data.text import EOS_ID, PAD_ID, SOS_ID
from m2l_l2m.decoding.config import TokenGenerationConfig
from m2l_l2m.decoding.lean_beam_search import lean_beam_search
from m2l_l2m.decoding.search import BeamResult
from m2l_l2m.decoding.token_sampling import sample_search
from m2l_l2m.errors import ConfigError
from m2l_l2m.models.decoding_state import reorder_state
from m2l_l2m.models.l2m_tokens import TokenLanguageToMotion
from m2l_l2m.models.phases import cycles_from_pace, paced_counts, spans_from_rests


@torch.no_grad()
def search_tokens(
    model: TokenLanguageToMotion,
    words: torch.Tensor,
    word_lengths: torch.Tensor,
    cfg: TokenGenerationConfig,
    codes: torch.Tensor | None = None,
) -> tuple[BeamResult, torch.Tensor | None]:
    """W token sequences for each of B sentences [B, L] with lengths [B], best first, and the
    sentences' predicted postures [B, F] (None without a posture head).

    :param codes: [B] the number of codes each sentence's motions must have (then EOS), in place of
        ``cfg.end``'s rule (for diagnostics: generation at a recording's own length).
    :raises ValueError: for ``end=duration`` with a model that has no duration head.
    """
    state, context = model.initial_state(words, word_lengths)
    posture, log_count, rests, pace = model.predict(context)
    predicted = None if log_count is None else log_count.exp()  # codes, from the duration head
    min_length, stop_at = cfg.min_length, None
    if codes is not None:
        min_length = stop_at = codes.to(words.device).clamp(1, cfg.max_length - 1)
    elif cfg.end == "duration":
        if predicted is None:
            raise ConfigError("model.generation.end=duration needs a model with a duration head (net.duration_head)")
        min_length = torch.clamp((predicted * (1 - cfg.duration_slack)).floor().long(), min=cfg.min_length)
        stop_at = torch.clamp((predicted * (1 + cfg.duration_slack)).ceil().long(), max=cfg.max_length - 1)
        stop_at = torch.maximum(stop_at, min_length)
    if model.cfg.progress_input:
        # the length the decoder paces itself by: the forced one, else the duration head's
        # (progress_input needs the duration head, TokenL2MConfig)
        totals = stop_at.float() if codes is not None else predicted
        named = model.named_counts(words) if model.cfg.count_input else None
        # the span input's action: the rest head's shares of that length (span_input needs it)
        spans = spans_from_rests(rests, totals) if model.cfg.span_input else None
        if model.cfg.pace_input:
            # where the sentence names no count, the phase runs at the pace head's period
            named = paced_counts(named, cycles_from_pace(pace, spans))
        state = model.decoder.with_totals(state, totals, named, spans)
    args = (model.step, reorder_state, state, words.shape[0], cfg.width, cfg.max_length, SOS_ID, EOS_ID, PAD_ID)
    if cfg.strategy == "beam":
        return lean_beam_search(*args, cfg.length_penalty, min_length=min_length, stop_at=stop_at), posture
    result = sample_search(*args, temperature=cfg.temperature, top_k=cfg.top_k, top_p=cfg.top_p, seed=cfg.seed,
                           length_penalty=cfg.length_penalty, min_length=min_length, stop_at=stop_at,
                           repeat_penalty=cfg.repeat_penalty)  # fmt: skip
    return result, posture


def amplitude_draws(sentences: int, width: int, scale: float, seed: int) -> torch.Tensor:
    """[sentences * width] log factors on the W motions' predicted spread, sentence by sentence
    in the order the search returns them (``generation.spread_draw``): 0 for each sentence's first
    (best) motion, which keeps the predicted spread, and for the others N(0, ``scale``²) drawn on the
    CPU with a generator seeded by ``seed`` (the generation's)."""
    generator = torch.Generator().manual_seed(seed * 1_000_003 + 999_983)
    factors = torch.randn(sentences, width, generator=generator) * scale
    factors[:, 0] = 0.0
    return factors.reshape(-1)
