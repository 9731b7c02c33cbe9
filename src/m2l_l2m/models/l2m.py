"""Language to motion (paper section 4.3): a layer-normalised BiGRU sentence encoder and a stacked
layer-normalised GRU decoder with a mixture-density output. Plain ``torch.nn``."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import NamedTuple

import torch
from torch import nn
from torch.nn import functional as F
from torch.nn.utils.rnn import pack_padded_sequence

from m2l_l2m.models.attention import ATTENTION_KINDS, Attention, Memory, length_mask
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
    # remedies for exposure bias (docs/experiments.md); the defaults are the paper's model
    reduction: int = 1  # r frames per decoder step (Tacotron)
    prenet: list[int] = field(default_factory=list)  # ReLU layers over the previous step (Tacotron 2: [256, 256])
    prenet_dropout: float = 0.0  # dropout on the previous step (after each prenet layer, or on the raw step)
    prenet_dropout_at_inference: bool = True  # Tacotron 2 keeps it on while generating
    input_noise: float = 0.0  # std of Gaussian noise added to the teacher-forced previous joints (training)
    feed_previous: bool = True  # False: the decoder never reads its previous step (only c and the progress)
    duration_head: bool = False  # predict the motion's log length from the sentence context
    progress_input: bool = False  # feed the decoder t / L and (L - t) / L (L: the true or predicted length)
    attention: bool = False  # the decoder's head also reads the words, attended with its top state (not in the paper)
    attention_kind: str = "luong"  # or "bahdanau"
    compile: bool = False  # the LN-GRU steps through torch.compile (models/gru.py); same results
    latent_size: int = 0  # a per-motion latent z (conditional VAE): 0 none; z shifts the decoder's context
    latent_units: int = 64  # per direction, the GRU of the latent's posterior over the motion
    context_to_head: bool = False  # the mixture head also reads the sentence's context, past the GRUs' layer norms

    def __post_init__(self) -> None:
        if self.reduction < 1:
            raise ValueError(f"model.net.reduction must be >= 1, got {self.reduction}")
        if not 0.0 <= self.prenet_dropout < 1.0:
            raise ValueError(f"model.net.prenet_dropout must be in [0, 1), got {self.prenet_dropout}")
        if self.input_noise < 0:
            raise ValueError(f"model.net.input_noise must be >= 0, got {self.input_noise}")
        if self.progress_input and not self.duration_head:
            raise ValueError("model.net.progress_input needs model.net.duration_head (generation needs a length)")
        if self.attention_kind not in ATTENTION_KINDS:
            raise ValueError(f"model.net.attention_kind must be one of {', '.join(ATTENTION_KINDS)}, "
                             f"got {self.attention_kind!r}")  # fmt: skip
        if self.latent_size < 0 or self.latent_units < 1:
            raise ValueError(f"model.net.latent_size must be >= 0 and latent_units >= 1, got {self.latent_size} "
                             f"and {self.latent_units}")  # fmt: skip
        object.__setattr__(self, "prenet", list(self.prenet))

    @property
    def context_size(self) -> int:
        return 2 * self.encoder_units

    @property
    def joints(self) -> int:
        return self.motion_features - 1

    @property
    def step_features(self) -> int:
        """Features of one decoder step: r frames' joints, then one active flag."""
        return self.reduction * self.joints + 1

    @property
    def frame_input_size(self) -> int:
        """Size of the previous step as the GRUs read it (after the prenet; + 2 progress features)."""
        return (self.prenet[-1] if self.prenet else self.step_features) + (2 if self.progress_input else 0)

    @property
    def inference_dropout_dims(self) -> int:
        """Normals per row and step that the generation's dropout masks are drawn from (0: none)."""
        if self.prenet_dropout == 0 or not self.prenet_dropout_at_inference or not self.feed_previous:
            return 0
        return sum(self.prenet) if self.prenet else self.step_features

    def to_dict(self) -> dict:
        return asdict(self)


class SentenceEncoder(nn.Module):
    """Word embedding and a stacked layer-normalised BiGRU; context c at each sentence's true end."""

    def __init__(self, cfg: L2MConfig) -> None:
        super().__init__()
        self.embedding = nn.Embedding(cfg.vocab_size, cfg.embedding_size)
        self.dropout = nn.Dropout(cfg.dropout)
        self.rnn = LayerNormBiGRU(cfg.embedding_size, cfg.encoder_units, cfg.encoder_layers, cfg.dropout, cfg.compile)

    def forward(self, words: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """[B, L] ids with true lengths [B] -> context [B, 2*units]."""
        _, context = self.rnn(self.dropout(self.embedding(words)), lengths)
        return context

    def encode(self, words: torch.Tensor, lengths: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """The context [B, 2*units], the top layer's output at every word [B, L, 2*units] and their
        mask [B, L] (True at real words), for attention."""
        outputs, context = self.rnn(self.dropout(self.embedding(words)), lengths)
        return context, outputs, length_mask(lengths.to(outputs.device), outputs.shape[1])


class SentenceEncoding(NamedTuple):
    """What the decoder reads of a sentence: the context [B, C] and, with attention, its memory."""

    context: torch.Tensor
    memory: Memory | None = None

    def select(self, index: torch.Tensor) -> SentenceEncoding:
        """Rows ``index`` of both (the diagnostics' context swap)."""
        memory = self.memory.select(index) if self.memory is not None else None
        return SentenceEncoding(self.context.index_select(0, index), memory)


@dataclass
class DecoderState:
    """Decoding state of N rows: hidden [layers, N, units], context projections [layers, N, 3*units],
    and with a duration head the steps done so far ``elapsed`` [N] and the predicted ``total`` [N]."""

    hidden: torch.Tensor
    context_proj: torch.Tensor
    elapsed: torch.Tensor | None = None
    total: torch.Tensor | None = None
    memory: Memory | None = None  # with attention: the sentence's words, rows [N, ...]
    context: torch.Tensor | None = None  # with context_to_head: the context the head reads, [N, C]

    def index_select(self, index: torch.Tensor) -> DecoderState:
        pick = lambda x: None if x is None else x.index_select(0, index)  # noqa: E731
        memory = self.memory.select(index) if self.memory is not None else None
        return DecoderState(self.hidden.index_select(1, index), self.context_proj.index_select(1, index),
                            pick(self.elapsed), pick(self.total), memory, pick(self.context))  # fmt: skip


def progress_features(elapsed: torch.Tensor, total: torch.Tensor) -> torch.Tensor:
    """[t / L, (L - t) / L] for steps done t and length L (both [...], in steps): [..., 2]."""
    total = total.clamp(min=1)
    return torch.stack([elapsed / total, (total - elapsed) / total], dim=-1)


class PreviousStepInput(nn.Module):
    """What the decoder reads of the previous step [..., G]: optional Gaussian noise on the joints
    (training), optional ReLU prenet layers, and dropout (in training, and where configured also in
    generation, with masks drawn from the caller's noise so that the search stays seeded)."""

    def __init__(self, cfg: L2MConfig) -> None:
        super().__init__()
        self.cfg = cfg
        sizes = [cfg.step_features, *cfg.prenet]
        self.layers = nn.ModuleList(nn.Linear(a, b) for a, b in zip(sizes[:-1], sizes[1:]))

    def _drop(self, x: torch.Tensor, normals: torch.Tensor | None) -> torch.Tensor:
        p = self.cfg.prenet_dropout
        if p == 0:
            return x
        if self.training:
            return F.dropout(x, p, training=True)
        if not self.cfg.prenet_dropout_at_inference:
            return x
        if normals is None:  # teacher-forced evaluation (validation loss): torch's own RNG
            return F.dropout(x, p, training=True)
        keep = normals > torch.special.ndtri(torch.tensor(p, dtype=normals.dtype, device=normals.device))
        return x * keep / (1 - p)

    def forward(self, steps: torch.Tensor, normals: torch.Tensor | None = None) -> torch.Tensor:
        """[..., G] -> [..., frame_input_size]; ``normals`` [..., inference_dropout_dims] in generation."""
        if not self.cfg.feed_previous:  # zeros of the usual size: the GRUs' weights keep their shape
            return steps.new_zeros(*steps.shape[:-1], self.cfg.prenet[-1] if self.cfg.prenet else steps.shape[-1])
        if self.training and self.cfg.input_noise > 0:
            noise = torch.randn_like(steps[..., :-1]) * self.cfg.input_noise
            steps = torch.cat([steps[..., :-1] + noise, steps[..., -1:]], dim=-1)
        if not self.layers:
            return self._drop(steps, normals)
        chunks = normals.split(self.cfg.prenet, dim=-1) if normals is not None else [None] * len(self.layers)
        x = steps
        for layer, chunk in zip(self.layers, chunks):
            x = self._drop(torch.relu(layer(x)), chunk)
        return x


class MotionDecoder(nn.Module):
    """Layer-normalised GRUs over [step t-1; c] (+ the layer below), an MDN head over all layers.

    A step is r frames (``reduction``): the head's mixture is over r*J joints, one flag per step.
    """

    def __init__(self, cfg: L2MConfig) -> None:
        super().__init__()
        self.cfg = cfg
        self.previous = PreviousStepInput(cfg)
        step_input = cfg.frame_input_size + cfg.context_size
        self.layers = nn.ModuleList(
            LayerNormGRUCell(step_input + (cfg.decoder_units if i > 0 else 0), cfg.decoder_units, compiled=cfg.compile)
            for i in range(cfg.decoder_layers)
        )
        self.dropout = nn.Dropout(cfg.dropout)
        # with attention the head also reads the words attended with the top layer's state
        self.attention = Attention(cfg.decoder_units, cfg.context_size, cfg.attention_kind) if cfg.attention else None
        self.head = MixtureDensityHead(
            cfg.decoder_layers * cfg.decoder_units + (cfg.context_size if cfg.attention else 0)
            + (cfg.context_size if cfg.context_to_head else 0),
            cfg.reduction * cfg.joints, cfg.components, cfg.min_scale,
        )  # fmt: skip

    def memory(self, values: torch.Tensor, mask: torch.Tensor) -> Memory:
        """The attention's memory of the encoder's word outputs [B, L, C] with mask [B, L]."""
        assert self.attention is not None
        return Memory(self.attention.keys(values), values, mask)

    def _head(self, outputs: list[torch.Tensor], memory: Memory | None, context: torch.Tensor | None) -> MixtureParams:
        """The mixture from the layers' outputs [..., H] each (and the attended words, and with
        ``context_to_head`` the context [B, C], broadcast over the steps of [B, T, H] outputs)."""
        if self.attention is not None:
            if memory is None:
                raise ValueError("a decoder with attention needs the sentence's word outputs (memory)")
            attended, _ = self.attention(outputs[-1], memory.keys, memory.values, memory.mask)
            outputs = [*outputs, attended]
        if self.cfg.context_to_head:
            if context is None:
                raise ValueError("a decoder with context_to_head needs the sentence's context")
            top = outputs[-1]
            outputs = [*outputs, context if top.dim() == 2 else context[:, None].expand(*top.shape[:2], -1)]
        return self.head(torch.cat(outputs, dim=-1))

    def forward(
        self, steps_in: torch.Tensor, context: torch.Tensor, step_lengths: torch.Tensor | None = None,
        memory: Memory | None = None,
    ) -> MixtureParams:  # fmt: skip
        """Teacher forcing: the distribution of each next step, leading shape [B, T].

        :param steps_in: [B, T, G] previous steps (the first a vector of ones).
        :param step_lengths: [B] true lengths in steps (for the progress input).
        :param memory: the words to attend to (needed with attention).
        """
        b, steps, _ = steps_in.shape
        frames_in = self.previous(steps_in)
        if self.cfg.progress_input:
            if step_lengths is None:
                raise ValueError("the progress input needs the motions' lengths")
            t = torch.arange(steps, device=steps_in.device, dtype=steps_in.dtype)[None].expand(b, steps)
            total = step_lengths.to(steps_in.dtype)[:, None].expand(b, steps)
            frames_in = torch.cat([frames_in, progress_features(t, total)], dim=-1)
        step_input = torch.cat([frames_in, context[:, None].expand(b, steps, context.shape[-1])], dim=-1)
        below, outputs = None, []
        for layer in self.layers:
            x = step_input if below is None else torch.cat([step_input, below], dim=-1)
            out, _ = layer(x)
            below = self.dropout(out)
            outputs.append(below)
        return self._head(outputs, memory, context)

    def initial_state(
        self, context: torch.Tensor, total_steps: torch.Tensor | None = None, memory: Memory | None = None
    ) -> DecoderState:
        """Zeros, and the context's share of each layer's input projection (computed once).

        :param total_steps: [N] predicted lengths in steps (a model with a duration head).
        :param memory: the words to attend to (with attention).
        """
        f, c = self.cfg.frame_input_size, self.cfg.context_size
        proj = torch.stack([context @ layer.weight_ih[:, f : f + c].t() for layer in self.layers])
        hidden = context.new_zeros(len(self.layers), context.shape[0], self.cfg.decoder_units)
        head_context = context if self.cfg.context_to_head else None
        if total_steps is None:
            return DecoderState(hidden, proj, memory=memory, context=head_context)
        elapsed = context.new_zeros(context.shape[0])
        return DecoderState(hidden, proj, elapsed, total_steps.to(context.dtype), memory, head_context)

    def step(
        self, frame: torch.Tensor, state: DecoderState, dropout_normals: torch.Tensor | None = None
    ) -> tuple[MixtureParams, DecoderState]:
        """One step (inference): previous steps [N, G] -> next-step distribution [N].

        :param dropout_normals: [N, inference_dropout_dims] normals for the prenet dropout masks.
        """
        f = self.cfg.frame_input_size
        frame = self.previous(frame, dropout_normals)
        if self.cfg.progress_input:
            frame = torch.cat([frame, progress_features(state.elapsed, state.total)], dim=-1)
        below, hiddens = None, []
        for i, layer in enumerate(self.layers):
            pre = frame @ layer.weight_ih[:, :f].t() + state.context_proj[i]
            if below is not None:
                pre = pre + below @ layer.weight_ih[:, f + self.cfg.context_size :].t()
            gi = layer._norm(pre, layer.ln_ih_weight, layer.ln_ih_bias)
            h = layer.step(gi, state.hidden[i])
            hiddens.append(h)
            below = h
        elapsed = None if state.elapsed is None else state.elapsed + 1
        next_state = DecoderState(torch.stack(hiddens), state.context_proj, elapsed, state.total, state.memory,
                                  state.context)  # fmt: skip
        return self._head(hiddens, state.memory, state.context), next_state


class Gaussian(NamedTuple):
    """A diagonal Gaussian: mean and log variance, [B, Z] each."""

    mean: torch.Tensor
    log_var: torch.Tensor

    def sample(self, normals: torch.Tensor) -> torch.Tensor:
        """mean + std * normals ([B, Z] standard normals)."""
        return self.mean + (0.5 * self.log_var).exp() * normals

    def kl_to(self, other: Gaussian) -> torch.Tensor:
        """KL(self || other) per row, summed over the dimensions: [B]."""
        log_ratio = self.log_var - other.log_var
        squared = (self.mean - other.mean) ** 2 / other.log_var.exp()
        return 0.5 * (log_ratio.exp() + squared - 1 - log_ratio).sum(-1)


class MotionPosterior(nn.Module):
    """q(z | motion): a bidirectional GRU over the motion's steps, its final states -> a Gaussian."""

    def __init__(self, cfg: L2MConfig) -> None:
        super().__init__()
        self.rnn = nn.GRU(cfg.step_features, cfg.latent_units, batch_first=True, bidirectional=True)
        self.out = nn.Linear(2 * cfg.latent_units, 2 * cfg.latent_size)

    def forward(self, steps: torch.Tensor, step_lengths: torch.Tensor) -> Gaussian:
        """:param steps: [B, T, G] motion steps; :param step_lengths: [B] (>= 1)."""
        packed = pack_padded_sequence(steps, step_lengths.clamp(min=1).cpu(), batch_first=True, enforce_sorted=False)
        _, h_n = self.rnn(packed)
        return Gaussian(*self.out(torch.cat([h_n[-2], h_n[-1]], -1)).chunk(2, -1))


class LanguageToMotion(nn.Module):
    """The language-to-motion model of the paper (figure 2b).

    With ``latent_size`` > 0 a conditional VAE: a per-motion latent z, inferred from the recorded
    motion in training (:class:`MotionPosterior`) and drawn from a prior given the sentence in
    generation, shifts the decoder's context by a learned projection, so that one draw decides
    what the sentence leaves open (a phase, a side) for the whole motion.
    """

    def __init__(self, cfg: L2MConfig) -> None:
        super().__init__()
        self.cfg = cfg
        self.encoder = SentenceEncoder(cfg)
        self.decoder = MotionDecoder(cfg)
        self.duration = (
            nn.Sequential(nn.Linear(cfg.context_size, 64), nn.ReLU(), nn.Linear(64, 1)) if cfg.duration_head else None
        )
        self.posterior = self.prior = self.latent_to_context = None
        if cfg.latent_size:
            self.posterior = MotionPosterior(cfg)
            self.prior = nn.Sequential(nn.Linear(cfg.context_size, 64), nn.Tanh(), nn.Linear(64, 2 * cfg.latent_size))
            self.latent_to_context = nn.Linear(cfg.latent_size, cfg.context_size)

    def latent_prior(self, context: torch.Tensor) -> Gaussian:
        """p(z | sentence) from the context [B, C]."""
        if self.prior is None:
            raise ValueError("this model has no latent (model.net.latent_size=0)")
        return Gaussian(*self.prior(context).chunk(2, -1))

    def with_latent(self, encoding: SentenceEncoding, z: torch.Tensor | None) -> SentenceEncoding:
        """The encoding whose context the latent z [B, Z] has shifted (unchanged when z is None)."""
        if z is None:
            return encoding
        if self.latent_to_context is None:
            raise ValueError("this model has no latent (model.net.latent_size=0)")
        return SentenceEncoding(encoding.context + self.latent_to_context(z), encoding.memory)

    def predict_log_length(self, context: torch.Tensor) -> torch.Tensor:
        """Context [B, C] -> the predicted log of each motion's length in 10 Hz frames, [B]."""
        if self.duration is None:
            raise ValueError("this model has no duration head (model.net.duration_head=false)")
        return self.duration(context)[:, 0]

    def predicted_steps(self, context: torch.Tensor, max_steps: int) -> torch.Tensor:
        """The predicted length in decoder steps, in [1, max_steps], [B] int64."""
        frames = self.predict_log_length(context).exp()
        return torch.ceil(frames / self.cfg.reduction).clamp(1, max_steps).long()

    def start_frames(self, n: int, device: torch.device) -> torch.Tensor:
        """The first decoder input: a vector of ones per row, [n, G]."""
        return torch.ones(n, self.cfg.step_features, device=device)

    def forward(
        self, words: torch.Tensor, word_lengths: torch.Tensor, motion: torch.Tensor,
        inputs: torch.Tensor | None = None, step_lengths: torch.Tensor | None = None,
    ) -> MixtureParams:  # fmt: skip
        """Distributions of steps 1..T given steps 0..T-1 of ``motion`` [B, T, G]: leading [B, T + 1].

        The inputs are [ones, step_1 .. step_T]; output t predicts step t+1, and output T the
        terminal (inactive) step after the end of the longest motion.

        :param inputs: [B, T + 1, G] decoder inputs to use instead (scheduled sampling).
        :param step_lengths: [B] true lengths in steps (needed by the progress input).
        """
        return self.decode(self.encode(words, word_lengths), motion, inputs, step_lengths)

    def encode(self, words: torch.Tensor, word_lengths: torch.Tensor) -> SentenceEncoding:
        """The sentence's context [B, C] and, with attention, the memory of its words."""
        if self.decoder.attention is None:
            return SentenceEncoding(self.encoder(words, word_lengths))
        context, values, mask = self.encoder.encode(words, word_lengths)
        return SentenceEncoding(context, self.decoder.memory(values, mask))

    def decode(
        self, encoding: SentenceEncoding | torch.Tensor, motion: torch.Tensor, inputs: torch.Tensor | None = None,
        step_lengths: torch.Tensor | None = None,
    ) -> MixtureParams:  # fmt: skip
        """:meth:`forward` from :meth:`encode`'s result (or a bare context [B, C] without attention)."""
        encoding = encoding if isinstance(encoding, SentenceEncoding) else SentenceEncoding(encoding)
        if inputs is None:
            inputs = self.teacher_inputs(motion)
        return self.decoder(inputs, encoding.context, step_lengths, encoding.memory)

    def teacher_inputs(self, motion: torch.Tensor) -> torch.Tensor:
        """[ones, step_1 .. step_T] for steps [B, T, G]: [B, T + 1, G]."""
        ones = self.start_frames(motion.shape[0], motion.device)[:, None]
        return torch.cat([ones, motion], dim=1)

    def initial_state(
        self, words: torch.Tensor, word_lengths: torch.Tensor, max_steps: int = 300,
        latent_normals: torch.Tensor | None = None,
    ) -> DecoderState:  # fmt: skip
        """The decoder's first state; with a duration head it carries the predicted lengths.

        :param latent_normals: [B, Z] standard normals for the latent's draw from its prior (a
            model with a latent; None: the prior's mean).
        """
        encoding = self.encode(words, word_lengths)
        total = self.predicted_steps(encoding.context, max_steps) if self.duration is not None else None
        if self.prior is not None:
            prior = self.latent_prior(encoding.context)
            z = prior.mean if latent_normals is None else prior.sample(latent_normals)
            encoding = self.with_latent(encoding, z)
        return self.decoder.initial_state(encoding.context, total, encoding.memory)


def parameter_report(model: LanguageToMotion) -> dict[str, int]:
    """Trainable parameters per component; ``embedding_and_head`` is the paper-comparable figure."""

    def count(module: nn.Module) -> int:
        return sum(p.numel() for p in module.parameters() if p.requires_grad)

    report = {
        "embedding": count(model.encoder.embedding),
        "encoder_rnn": count(model.encoder.rnn),
        "prenet": count(model.decoder.previous),
        "decoder_rnn": sum(count(layer) for layer in model.decoder.layers),
        "head": count(model.decoder.head),
        "duration_head": count(model.duration) if model.duration is not None else 0,
    }
    if model.posterior is not None:
        report["latent"] = count(model.posterior) + count(model.prior) + count(model.latent_to_context)
    if model.decoder.attention is not None:
        report["attention"] = count(model.decoder.attention)
    report["embedding_and_head"] = report["embedding"] + report["head"]
    report["total"] = sum(v for k, v in report.items() if k != "embedding_and_head")
    return report


PAPER_PARAMETERS = {"total": 5_446_517, "embedding_and_head": 2_224_997}
