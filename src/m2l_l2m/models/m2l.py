"""Motion to language (paper section 4.2): a bidirectional GRU encoder and a stacked GRU decoder.

Plain ``torch.nn``; nothing here knows about Lightning.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
from torch import nn
from torch.nn.utils.rnn import pack_padded_sequence


@dataclass(frozen=True)
class M2LConfig:
    """Sizes of the motion-to-language model; the defaults are the paper's table 1."""

    vocab_size: int
    motion_features: int = 45  # 44 joints + the active flag
    encoder_layers: int = 2
    encoder_units: int = 64  # per direction
    decoder_layers: int = 2
    decoder_units: int = 128
    embedding_size: int = 64
    dropout: float = 0.4

    @property
    def context_size(self) -> int:
        return 2 * self.encoder_units

    def to_dict(self) -> dict:
        return asdict(self)


class MotionEncoder(nn.Module):
    """Stacked bidirectional GRU; forward and backward outputs are concatenated between layers."""

    def __init__(self, cfg: M2LConfig) -> None:
        super().__init__()
        self.rnn = nn.GRU(
            cfg.motion_features,
            cfg.encoder_units,
            num_layers=cfg.encoder_layers,
            bidirectional=True,
            batch_first=True,
            dropout=cfg.dropout if cfg.encoder_layers > 1 else 0.0,
        )

    def forward(self, motion: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """Context vectors c [B, 2*units]: the top layer's final forward and backward states.

        :param motion: [B, T, F] padded motions.
        :param lengths: [B] true lengths; the sequences are packed, so padding never enters c.
        """
        packed = pack_padded_sequence(motion, lengths.cpu(), batch_first=True, enforce_sorted=False)
        _, h_n = self.rnn(packed)  # [layers * 2, B, units], layer-major, forward before backward
        return torch.cat([h_n[-2], h_n[-1]], dim=-1)


class WordDecoder(nn.Module):
    """Stacked GRU over [embedding of word t-1; c] (+ the layer below), softmax over all layers' outputs."""

    def __init__(self, cfg: M2LConfig) -> None:
        super().__init__()
        self.cfg = cfg
        step_input = cfg.embedding_size + cfg.context_size
        self.embedding = nn.Embedding(cfg.vocab_size, cfg.embedding_size)
        self.layers = nn.ModuleList(
            nn.GRU(step_input + (cfg.decoder_units if i > 0 else 0), cfg.decoder_units, batch_first=True)
            for i in range(cfg.decoder_layers)
        )
        self.dropout = nn.Dropout(cfg.dropout)
        self.output = nn.Linear(cfg.decoder_layers * cfg.decoder_units, cfg.vocab_size)

    def initial_state(self, batch: int, device: torch.device) -> torch.Tensor:
        """[layers, B, units] zeros."""
        return torch.zeros(self.cfg.decoder_layers, batch, self.cfg.decoder_units, device=device)

    def forward(
        self, words: torch.Tensor, context: torch.Tensor, state: torch.Tensor | None = None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Logits for the next word after each input word.

        :param words: [B, L] input ids (SOS w_1 ... for teacher forcing, or [B, 1] when decoding).
        :param context: [B, C] context vectors.
        :param state: [layers, B, units] hidden states, zeros when None.
        :return: (logits [B, L, V], new state [layers, B, units]).
        """
        b, steps = words.shape
        if state is None:
            state = self.initial_state(b, words.device)
        step_input = torch.cat(
            [self.dropout(self.embedding(words)), context.unsqueeze(1).expand(b, steps, context.shape[-1])], dim=-1
        )
        outputs, states, below = [], [], None
        for i, layer in enumerate(self.layers):
            x = step_input if below is None else torch.cat([step_input, below], dim=-1)
            out, h = layer(x, state[i : i + 1])
            below = self.dropout(out)
            outputs.append(below)
            states.append(h)
        logits = self.output(torch.cat(outputs, dim=-1))
        return logits, torch.cat(states, dim=0)


class MotionToLanguage(nn.Module):
    """The motion-to-language model of the paper (figure 2a)."""

    def __init__(self, cfg: M2LConfig) -> None:
        super().__init__()
        self.cfg = cfg
        self.encoder = MotionEncoder(cfg)
        self.decoder = WordDecoder(cfg)

    def forward(self, motion: torch.Tensor, motion_lengths: torch.Tensor, words_in: torch.Tensor) -> torch.Tensor:
        """Teacher-forced logits [B, L, V] for ``words_in`` [B, L] (SOS w_1 ... w_{L-1})."""
        context = self.encoder(motion, motion_lengths)
        logits, _ = self.decoder(words_in, context)
        return logits

    def step(
        self, tokens: torch.Tensor, state: tuple[torch.Tensor, torch.Tensor, list[torch.Tensor]]
    ) -> tuple[torch.Tensor, tuple[torch.Tensor, torch.Tensor, list[torch.Tensor]]]:
        """One decoding step (inference: no dropout): log-probabilities [N, V] of the word after ``tokens`` [N].

        :param state: from :meth:`initial_state`: (hidden [layers, N, units], context projections
            [layers, N, 3*units], per-layer word projections [V, 3*units]).
        """
        hidden, context_proj, word_proj = state
        units = self.cfg.decoder_units
        new_hidden, below = [], None
        for i, layer in enumerate(self.decoder.layers):
            gi = word_proj[i].index_select(0, tokens) + context_proj[i]
            if below is not None:
                gi = gi + below @ layer.weight_ih_l0[:, -units:].t()
            h = hidden[i]
            gh = torch.addmm(layer.bias_hh_l0, h, layer.weight_hh_l0.t())
            r, z, n = gi.chunk(3, dim=-1)
            hr, hz, hn = gh.chunk(3, dim=-1)
            r, z = torch.sigmoid(r + hr), torch.sigmoid(z + hz)
            n = torch.tanh(n + r * hn)
            h = n + z * (h - n)  # (1 - z) * n + z * h
            new_hidden.append(h)
            below = h
        logits = self.decoder.output(torch.cat(new_hidden, dim=-1))
        return torch.log_softmax(logits.float(), dim=-1), (torch.stack(new_hidden), context_proj, word_proj)

    def initial_state(
        self, motion: torch.Tensor, motion_lengths: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor, list[torch.Tensor]]:
        """Decoding state after encoding.

        The input projection of a GRU layer splits into parts for the word embedding, the context
        and the layer below; the first two are computed once here (per vocabulary word and per
        motion) instead of at every step, which makes beam decoding about a third cheaper.
        """
        context = self.encoder(motion, motion_lengths)
        e, c = self.cfg.embedding_size, self.cfg.context_size
        embedding = self.decoder.embedding.weight
        word_proj, context_proj = [], []
        for layer in self.decoder.layers:
            w = layer.weight_ih_l0
            word_proj.append(torch.addmm(layer.bias_ih_l0, embedding, w[:, :e].t()))
            context_proj.append(context @ w[:, e : e + c].t())
        hidden = self.decoder.initial_state(motion.shape[0], motion.device)
        return hidden, torch.stack(context_proj), word_proj


def reorder_state(
    state: tuple[torch.Tensor, torch.Tensor, list[torch.Tensor]], index: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor, list[torch.Tensor]]:
    """Select rows ``index`` [N'] of a decoding state (rows are dimension 1; word projections are shared)."""
    hidden, context_proj, word_proj = state
    return hidden.index_select(1, index), context_proj.index_select(1, index), word_proj


def masked_cross_entropy(logits: torch.Tensor, targets: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
    """Mean cross entropy over the real target words only.

    :param logits: [B, L, V]; :param targets: [B, L] ids; :param lengths: [B] real targets per row.
    """
    mask = torch.arange(targets.shape[1], device=targets.device)[None, :] < lengths[:, None]
    losses = nn.functional.cross_entropy(logits.transpose(1, 2), targets, reduction="none")
    return (losses * mask).sum() / mask.sum().clamp(min=1)


PAPER_PARAMETERS = {"total": 843_456, "without_embedding_and_output": 414_720}


def parameter_report(model: MotionToLanguage) -> dict[str, int]:
    """Trainable parameters per component, and the Keras-equivalent count (one bias per gate).

    torch's GRU carries two bias vectors per gate (input and recurrent), Keras's one, so each GRU
    layer and direction has 3 * units more parameters here than in the paper's count.
    """

    def count(module: nn.Module) -> int:
        return sum(p.numel() for p in module.parameters() if p.requires_grad)

    cfg = model.cfg
    extra_bias = 3 * (2 * cfg.encoder_layers * cfg.encoder_units + cfg.decoder_layers * cfg.decoder_units)
    report = {
        "encoder": count(model.encoder),
        "decoder_rnn": sum(count(layer) for layer in model.decoder.layers),
        "embedding": count(model.decoder.embedding),
        "output": count(model.decoder.output),
    }
    report["total"] = sum(report.values())
    report["without_embedding_and_output"] = report["encoder"] + report["decoder_rnn"]
    report["second_gru_bias"] = extra_bias
    report["total_keras_equivalent"] = report["total"] - extra_bias
    return report
