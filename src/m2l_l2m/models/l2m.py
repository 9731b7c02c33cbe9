"""Language to motion (paper section 4.3): a layer-normalised BiGRU sentence encoder and a stacked
layer-normalised GRU decoder with a mixture-density output. Plain ``torch.nn``."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
from torch import nn

from m2l_l2m.data.text import UNK_ID
from m2l_l2m.errors import ConfigError
from m2l_l2m.models.attention import length_mask
from m2l_l2m.models.gru import LayerNormBiGRU, LayerNormGRUCell
from m2l_l2m.models.mdn import MixtureDensityHead, MixtureParams
from m2l_l2m.models.parameters import parameter_count
from m2l_l2m.models.phases import progress_features
from m2l_l2m.models.retired import drop_retired
from m2l_l2m.models.word_embedding import WordTable, check_word_vector_options, word_embedding

RETIRED_OPTIONS = {
    "prenet": [], "prenet_dropout": 0.0, "prenet_dropout_at_inference": True, "input_noise": 0.0,
    "attention": False, "attention_kind": "luong", "compile": False, "latent_size": 0, "latent_units": 64,
    "context_to_head": False,
}  # fmt: skip
"""``model.net`` options measured without a gain (docs/models.md, "Retired options"), with the value at
which each did nothing: what older checkpoints hold."""
RETIRED_IN = "f6cd456"  # the last commit that has them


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
    feed_previous: bool = True  # False: the decoder never reads its previous step (only c and the progress)
    duration_head: bool = False  # predict the motion's log length from the sentence context
    progress_input: bool = False  # feed the decoder t / L and (L - t) / L (L: the true or predicted length)
    # pretrained word vectors in the sentence encoder (models/word_embedding.py); None: learned embeddings
    word_vectors: str | None = None  # glove-6b-50d
    word_vectors_mode: str = "frozen"  # frozen | fine_tuned | hybrid
    word_vectors_dropout: float = 0.05  # hybrid: the share of training words read without their learned part
    word_vectors_limit: int = 200_000  # the vectors' most frequent words added to the input vocabulary
    word_dropout: float = 0.0  # the share of a training sentence's words the encoder reads as UNK

    def __post_init__(self) -> None:
        check_word_vector_options(self.word_vectors_mode)
        if not 0.0 <= self.word_dropout < 1.0:
            raise ConfigError(f"model.net.word_dropout must be in [0, 1), got {self.word_dropout}")
        if self.reduction < 1:
            raise ConfigError(f"model.net.reduction must be >= 1, got {self.reduction}")
        if self.progress_input and not self.duration_head:
            raise ConfigError("model.net.progress_input needs model.net.duration_head (generation needs a length)")

    @classmethod
    def from_options(cls, vocab_size: int, motion_features: int, **net: object) -> L2MConfig:
        """From ``model.net`` (or a checkpoint's): retired options are dropped where they hold the value
        at which they did nothing, and refused otherwise.

        :raises ValueError: naming a retired option set to something else.
        """
        kept = drop_retired(net, RETIRED_OPTIONS, "model.net.", RETIRED_IN)
        return cls(vocab_size=vocab_size, motion_features=motion_features, **kept)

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
        """Size of the previous step as the GRUs read it (+ 2 progress features)."""
        return self.step_features + (2 if self.progress_input else 0)

    def to_dict(self) -> dict:
        return asdict(self)


class SentenceEncoder(nn.Module):
    """Word embedding and a stacked layer-normalised BiGRU; context c at each sentence's true end.

    With ``cfg.word_dropout`` p > 0, in training each word (not SOS, EOS or PAD) is read as UNK with
    probability p (word dropout, Bowman et al. 2016), so that no one word's presence decides the
    context (a "squats" the grammar always writes with "down") and UNK itself is learnt, the
    reading of a word the model cannot read. Only the encoder's reading changes: the ids that other
    inputs read (the count's words) stay as they are.

    :param word_table: the pretrained vectors of every input id, with ``cfg.word_vectors`` (else None).
    """

    def __init__(self, cfg: L2MConfig, word_table: WordTable | None = None) -> None:
        super().__init__()
        if (cfg.word_vectors is None) != (word_table is None):
            raise ValueError("model.net.word_vectors and the word table come together (one is missing)")
        self.embedding = word_embedding(
            cfg.vocab_size, cfg.embedding_size, word_table, cfg.word_vectors_mode, cfg.word_vectors_dropout
        )
        self.dropout = nn.Dropout(cfg.dropout)
        self.word_dropout = cfg.word_dropout
        self.rnn = LayerNormBiGRU(cfg.embedding_size, cfg.encoder_units, cfg.encoder_layers, cfg.dropout)

    def _read(self, words: torch.Tensor) -> torch.Tensor:
        """[B, L] ids -> [B, L] embedded inputs, word dropout applied in training."""
        if self.training and self.word_dropout > 0:
            dropped = (words > UNK_ID) & (torch.rand(words.shape, device=words.device) < self.word_dropout)
            words = words.masked_fill(dropped, UNK_ID)
        return self.dropout(self.embedding(words))

    def forward(self, words: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """[B, L] ids with true lengths [B] -> context [B, 2*units]."""
        _, context = self.rnn(self._read(words), lengths)
        return context

    def encode(self, words: torch.Tensor, lengths: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """The context [B, 2*units], the top layer's output at every word [B, L, 2*units] and their
        mask [B, L] (True at real words), for a decoder that attends to the words (the token model's)."""
        outputs, context = self.rnn(self._read(words), lengths)
        return context, outputs, length_mask(lengths.to(outputs.device), outputs.shape[1])


@dataclass
class DecoderState:
    """Decoding state of N rows: hidden [layers, N, units], context projections [layers, N, 3*units],
    and with a duration head the steps done so far ``elapsed`` [N] and the predicted ``total`` [N]."""

    hidden: torch.Tensor
    context_proj: torch.Tensor
    elapsed: torch.Tensor | None = None
    total: torch.Tensor | None = None

    def index_select(self, index: torch.Tensor) -> DecoderState:
        pick = lambda x: None if x is None else x.index_select(0, index)  # noqa: E731
        return DecoderState(self.hidden.index_select(1, index), self.context_proj.index_select(1, index),
                            pick(self.elapsed), pick(self.total))  # fmt: skip


class MotionDecoder(nn.Module):
    """Layer-normalised GRUs over [step t-1; c] (+ the layer below), an MDN head over all layers.

    A step is r frames (``reduction``): the head's mixture is over r*J joints, one flag per step.
    """

    def __init__(self, cfg: L2MConfig) -> None:
        super().__init__()
        self.cfg = cfg
        step_input = cfg.frame_input_size + cfg.context_size
        self.layers = nn.ModuleList(
            LayerNormGRUCell(step_input + (cfg.decoder_units if i > 0 else 0), cfg.decoder_units)
            for i in range(cfg.decoder_layers)
        )
        self.dropout = nn.Dropout(cfg.dropout)
        self.head = MixtureDensityHead(cfg.decoder_layers * cfg.decoder_units, cfg.reduction * cfg.joints,
                                       cfg.components, cfg.min_scale)  # fmt: skip

    def previous(self, steps: torch.Tensor) -> torch.Tensor:
        """What the GRUs read of the previous steps [..., G]: the steps, or zeros of their size
        without ``feed_previous`` (the weights keep their shape)."""
        return steps if self.cfg.feed_previous else torch.zeros_like(steps)

    def forward(
        self, steps_in: torch.Tensor, context: torch.Tensor, step_lengths: torch.Tensor | None = None
    ) -> MixtureParams:
        """Teacher forcing: the distribution of each next step, leading shape [B, T].

        :param steps_in: [B, T, G] previous steps (the first a vector of ones).
        :param step_lengths: [B] true lengths in steps (for the progress input).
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
        return self.head(torch.cat(outputs, dim=-1))

    def initial_state(self, context: torch.Tensor, total_steps: torch.Tensor | None = None) -> DecoderState:
        """Zeros, and the context's share of each layer's input projection (computed once).

        :param total_steps: [N] predicted lengths in steps (a model with a duration head).
        """
        f = self.cfg.frame_input_size
        proj = torch.stack([layer.partial_projection(context, f) for layer in self.layers])
        hidden = context.new_zeros(len(self.layers), context.shape[0], self.cfg.decoder_units)
        if total_steps is None:
            return DecoderState(hidden, proj)
        return DecoderState(hidden, proj, context.new_zeros(context.shape[0]), total_steps.to(context.dtype))

    def step(self, frame: torch.Tensor, state: DecoderState) -> tuple[MixtureParams, DecoderState]:
        """One step (inference): previous steps [N, G] -> next-step distribution [N]."""
        below_start = self.cfg.frame_input_size + self.cfg.context_size
        frame = self.previous(frame)
        if self.cfg.progress_input:
            frame = torch.cat([frame, progress_features(state.elapsed, state.total)], dim=-1)
        below, hiddens = None, []
        for i, layer in enumerate(self.layers):
            projection = layer.partial_projection(frame, 0) + state.context_proj[i]
            if below is not None:
                projection = projection + layer.partial_projection(below, below_start)
            h = layer.step_projected(projection, state.hidden[i])
            hiddens.append(h)
            below = h
        elapsed = None if state.elapsed is None else state.elapsed + 1
        next_state = DecoderState(torch.stack(hiddens), state.context_proj, elapsed, state.total)
        return self.head(torch.cat(hiddens, dim=-1)), next_state


class LanguageToMotion(nn.Module):
    """The language-to-motion model of the paper (figure 2b), with the optional duration head.

    :param word_table: with ``cfg.word_vectors``, the sentence encoder's pretrained vectors.
    """

    def __init__(self, cfg: L2MConfig, word_table: WordTable | None = None) -> None:
        super().__init__()
        self.cfg = cfg
        self.encoder = SentenceEncoder(cfg, word_table)
        self.decoder = MotionDecoder(cfg)
        self.duration = (
            nn.Sequential(nn.Linear(cfg.context_size, 64), nn.ReLU(), nn.Linear(64, 1)) if cfg.duration_head else None
        )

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
        self,
        words: torch.Tensor,
        word_lengths: torch.Tensor,
        motion: torch.Tensor,
        step_lengths: torch.Tensor | None = None,
    ) -> MixtureParams:
        """Distributions of steps 1..T given steps 0..T-1 of ``motion`` [B, T, G]: leading [B, T + 1].

        The inputs are [ones, step_1 .. step_T]; output t predicts step t+1, and output T the
        terminal (inactive) step after the end of the longest motion.

        :param step_lengths: [B] true lengths in steps (needed by the progress input).
        """
        return self.decode(self.encode(words, word_lengths), motion, step_lengths)

    def encode(self, words: torch.Tensor, word_lengths: torch.Tensor) -> torch.Tensor:
        """The sentence's context [B, C]."""
        return self.encoder(words, word_lengths)

    def decode(
        self, context: torch.Tensor, motion: torch.Tensor, step_lengths: torch.Tensor | None = None
    ) -> MixtureParams:
        """:meth:`forward` from :meth:`encode`'s context [B, C]."""
        return self.decoder(self.teacher_inputs(motion), context, step_lengths)

    def teacher_inputs(self, motion: torch.Tensor) -> torch.Tensor:
        """[ones, step_1 .. step_T] for steps [B, T, G]: [B, T + 1, G]."""
        ones = self.start_frames(motion.shape[0], motion.device)[:, None]
        return torch.cat([ones, motion], dim=1)

    def initial_state(self, words: torch.Tensor, word_lengths: torch.Tensor, max_steps: int = 300) -> DecoderState:
        """The decoder's first state; with a duration head it carries the predicted lengths."""
        context = self.encode(words, word_lengths)
        total = self.predicted_steps(context, max_steps) if self.duration is not None else None
        return self.decoder.initial_state(context, total)


def parameter_report(model: LanguageToMotion) -> dict[str, int]:
    """Trainable parameters per component; ``embedding_and_head`` is the paper-comparable figure."""

    def count(module: nn.Module) -> int:
        return parameter_count(module, trainable_only=True)

    report = {
        "embedding": count(model.encoder.embedding),
        "encoder_rnn": count(model.encoder.rnn),
        "decoder_rnn": sum(count(layer) for layer in model.decoder.layers),
        "head": count(model.decoder.head),
        "duration_head": count(model.duration) if model.duration is not None else 0,
    }
    report["embedding_and_head"] = report["embedding"] + report["head"]
    report["total"] = sum(v for k, v in report.items() if k != "embedding_and_head")
    return report


PAPER_PARAMETERS = {"total": 5_446_517, "embedding_and_head": 2_224_997}
