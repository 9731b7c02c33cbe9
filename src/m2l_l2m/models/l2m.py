"""Language to motion (paper section 4.3): a layer-normalised BiGRU sentence encoder and a stacked
layer-normalised GRU decoder with a mixture-density output. Plain ``torch.nn``."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
from torch import nn

from m2l_l2m.models.gru import LayerNormBiGRU, LayerNormGRUCell
from m2l_l2m.models.mdn import MixtureDensityHead, MixtureParams


@dataclass(frozen=True)
class L2MConfig:
    """Sizes of the language-to-motion model; the defaults are the paper's table 1."""

    vocab_size: int
    motion_features: int = 45  # 44 joints + the active flag
    encoder_layers: int = 2
    encoder_units: int = 64  # per direction
    decoder_layers: int = 3
    decoder_units: int = 400
    embedding_size: int = 64
    dropout: float = 0.1
    components: int = 20
    min_scale: float = 1e-3

    @property
    def context_size(self) -> int:
        return 2 * self.encoder_units

    def to_dict(self) -> dict:
        return asdict(self)


class SentenceEncoder(nn.Module):
    """Word embedding and a stacked layer-normalised BiGRU; context c at each sentence's true end."""

    def __init__(self, cfg: L2MConfig) -> None:
        super().__init__()
        self.embedding = nn.Embedding(cfg.vocab_size, cfg.embedding_size)
        self.dropout = nn.Dropout(cfg.dropout)
        self.rnn = LayerNormBiGRU(cfg.embedding_size, cfg.encoder_units, cfg.encoder_layers, cfg.dropout)

    def forward(self, words: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """[B, L] ids with true lengths [B] -> context [B, 2*units]."""
        _, context = self.rnn(self.dropout(self.embedding(words)), lengths)
        return context


@dataclass
class DecoderState:
    """Decoding state of N rows: hidden [layers, N, units] and context projections [layers, N, 3*units]."""

    hidden: torch.Tensor
    context_proj: torch.Tensor

    def index_select(self, index: torch.Tensor) -> DecoderState:
        return DecoderState(self.hidden.index_select(1, index), self.context_proj.index_select(1, index))


class MotionDecoder(nn.Module):
    """Layer-normalised GRUs over [frame t-1; c] (+ the layer below), an MDN head over all layers."""

    def __init__(self, cfg: L2MConfig) -> None:
        super().__init__()
        self.cfg = cfg
        step_input = cfg.motion_features + cfg.context_size
        self.layers = nn.ModuleList(
            LayerNormGRUCell(step_input + (cfg.decoder_units if i > 0 else 0), cfg.decoder_units)
            for i in range(cfg.decoder_layers)
        )
        self.dropout = nn.Dropout(cfg.dropout)
        self.head = MixtureDensityHead(
            cfg.decoder_layers * cfg.decoder_units, cfg.motion_features - 1, cfg.components, cfg.min_scale
        )

    def forward(self, frames_in: torch.Tensor, context: torch.Tensor) -> MixtureParams:
        """Teacher forcing: the distribution of each next frame, leading shape [B, T].

        :param frames_in: [B, T, F] previous frames (the first a vector of ones).
        """
        b, steps, _ = frames_in.shape
        step_input = torch.cat([frames_in, context[:, None].expand(b, steps, context.shape[-1])], dim=-1)
        below, outputs = None, []
        for layer in self.layers:
            x = step_input if below is None else torch.cat([step_input, below], dim=-1)
            out, _ = layer(x)
            below = self.dropout(out)
            outputs.append(below)
        return self.head(torch.cat(outputs, dim=-1))

    def initial_state(self, context: torch.Tensor) -> DecoderState:
        """Zeros, and the context's share of each layer's input projection (computed once)."""
        f, c = self.cfg.motion_features, self.cfg.context_size
        proj = torch.stack([context @ layer.weight_ih[:, f : f + c].t() for layer in self.layers])
        hidden = context.new_zeros(len(self.layers), context.shape[0], self.cfg.decoder_units)
        return DecoderState(hidden, proj)

    def step(self, frame: torch.Tensor, state: DecoderState) -> tuple[MixtureParams, DecoderState]:
        """One step (inference, no dropout): previous frames [N, F] -> next-frame distribution [N]."""
        f = self.cfg.motion_features
        below, hiddens = None, []
        for i, layer in enumerate(self.layers):
            pre = frame @ layer.weight_ih[:, :f].t() + state.context_proj[i]
            if below is not None:
                pre = pre + below @ layer.weight_ih[:, f + self.cfg.context_size :].t()
            gi = layer._norm(pre, layer.ln_ih_weight, layer.ln_ih_bias)
            h = layer.step(gi, state.hidden[i])
            hiddens.append(h)
            below = h
        return self.head(torch.cat(hiddens, dim=-1)), DecoderState(torch.stack(hiddens), state.context_proj)


class LanguageToMotion(nn.Module):
    """The language-to-motion model of the paper (figure 2b)."""

    def __init__(self, cfg: L2MConfig) -> None:
        super().__init__()
        self.cfg = cfg
        self.encoder = SentenceEncoder(cfg)
        self.decoder = MotionDecoder(cfg)

    def start_frames(self, n: int, device: torch.device) -> torch.Tensor:
        """The first decoder input: a vector of ones per row, [n, F]."""
        return torch.ones(n, self.cfg.motion_features, device=device)

    def forward(self, words: torch.Tensor, word_lengths: torch.Tensor, motion: torch.Tensor) -> MixtureParams:
        """Distributions of frames 1..T given frames 0..T-1 of ``motion`` [B, T, F]: leading [B, T + 1].

        The inputs are [ones, frame_1 .. frame_T]; output t predicts frame t+1, and output T the
        terminal (inactive) frame after the end of the longest motion.
        """
        context = self.encoder(words, word_lengths)
        ones = self.start_frames(motion.shape[0], motion.device)[:, None]
        return self.decoder(torch.cat([ones, motion], dim=1), context)

    def initial_state(self, words: torch.Tensor, word_lengths: torch.Tensor) -> DecoderState:
        return self.decoder.initial_state(self.encoder(words, word_lengths))


def parameter_report(model: LanguageToMotion) -> dict[str, int]:
    """Trainable parameters per component; ``embedding_and_head`` is the paper-comparable figure."""

    def count(module: nn.Module) -> int:
        return sum(p.numel() for p in module.parameters() if p.requires_grad)

    report = {
        "embedding": count(model.encoder.embedding),
        "encoder_rnn": count(model.encoder.rnn),
        "decoder_rnn": sum(count(layer) for layer in model.decoder.layers),
        "head": count(model.decoder.head),
    }
    report["embedding_and_head"] = report["embedding"] + report["head"]
    report["total"] = sum(v for k, v in report.items() if k != "embedding_and_head")
    return report


PAPER_PARAMETERS = {"total": 5_446_517, "embedding_and_head": 2_224_997}
