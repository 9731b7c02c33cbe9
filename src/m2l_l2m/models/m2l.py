"""Motion to language (paper section 4.2): a bidirectional GRU encoder and a stacked GRU decoder.

Plain ``torch.nn``; nothing here knows about Lightning.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
from torch import nn

from m2l_l2m.errors import ConfigError
from m2l_l2m.models.attention import ATTENTION_KINDS, Attention, Memory, length_mask
from m2l_l2m.models.bigru import bidirectional_gru
from m2l_l2m.models.coverage import COVERAGE_FEATURES, coverage_features, coverage_step
from m2l_l2m.models.decoding_state import DecodingState
from m2l_l2m.models.input_feeding import input_fed_layers
from m2l_l2m.models.kind_context import KindContext
from m2l_l2m.models.phases import COUNT_FEATURES, PROGRESS_FEATURES, phase_inputs
from m2l_l2m.models.step_heads import build_step_head
from m2l_l2m.models.word_embedding import WordTable, check_word_vector_options, embedding_table, word_embedding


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
    attention: bool = False  # the paper has none: its future work
    attention_kind: str = "luong"  # or "bahdanau"
    input_feeding: bool = False  # each step also reads the step before's attended outputs (needs attention)
    coverage: bool = False  # the output also reads how new the attended frames are (needs attention)
    progress_input: bool = False  # the decoder also reads t / N and (N - t) / N (the token model; N: its codes)
    count_input: bool = False  # ... and the phase of the sentence's named count over N (needs progress_input)
    span_input: bool = False  # ... the count's phase over the action's span of steps alone (needs count_input)
    step_head: bool = False  # a head reads where the motion's next step starts
    step_head_input: str = "encoder"  # ... from the encoder's outputs, or "frames" through a BiGRU of its own
    step_head_target: str = "starts"  # ... as a logit per frame that a step starts, "kinds" (each frame's), or both
    step_kinds: int = 0  # the corpus's step kinds (the module sets it from the data)
    step_kind_balance: bool = False  # a kind head's loss weighs each kind of the batch alike (models/step_kinds.py)
    step_kind_context: bool = False  # the context also reads the kinds the step head reads (models/kind_context.py)
    word_vectors: str | None = None  # the word embedding from pretrained vectors (glove-6b-50d); None: learned
    word_vectors_mode: str = "frozen"  # frozen | fine_tuned | hybrid (models/word_embedding.py)
    word_vectors_dropout: float = 0.05  # hybrid: the share of words read without their learned part
    word_vectors_limit: int = 200_000  # the vectors' words read (the describer's vocabulary stays the training words)

    def __post_init__(self) -> None:
        check_word_vector_options(self.word_vectors_mode)
        if self.attention_kind not in ATTENTION_KINDS:
            raise ConfigError(f"model.net.attention_kind must be one of {', '.join(ATTENTION_KINDS)}, "
                             f"got {self.attention_kind!r}")  # fmt: skip
        if self.input_feeding and not self.attention:
            raise ConfigError("model.net.input_feeding needs model.net.attention (it feeds the attended outputs)")
        if self.coverage and not self.attention:
            raise ConfigError("model.net.coverage needs model.net.attention (it sums the attention weights)")
        if self.count_input and not self.progress_input:
            raise ConfigError("model.net.count_input needs model.net.progress_input (both pace by the length)")
        if self.span_input and not self.count_input:
            raise ConfigError("model.net.span_input needs model.net.count_input (it places the count's phase)")
        kind_head = self.step_head and self.step_head_target in ("kinds", "kinds_starts")
        # the balance is a setting of a kind head's loss, unused without a head (as step_head_target is)
        for name, asked in (("step_kind_balance", self.step_kind_balance and self.step_head),
                            ("step_kind_context", self.step_kind_context)):  # fmt: skip
            if asked and not kind_head:
                raise ConfigError(f"model.net.{name} needs model.net.step_head with step_head_target "
                                  "kinds or kinds_starts (it is about the head's kinds)")  # fmt: skip

    @property
    def context_size(self) -> int:
        return 2 * self.encoder_units

    @property
    def step_extras(self) -> int:
        """Inputs a decoder step reads beside the token and the context (the progress, the count's phase)."""
        return (PROGRESS_FEATURES if self.progress_input else 0) + (COUNT_FEATURES if self.count_input else 0)

    @property
    def fed_size(self) -> int:
        """The size of the attended outputs each step reads with input feeding (0 without)."""
        return self.context_size if self.input_feeding else 0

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
        :param lengths: [B] true lengths; padding never enters c (:func:`bidirectional_gru`).
        """
        _, h_n = bidirectional_gru(self.rnn, motion, lengths)  # [layers * 2, B, units], forward before backward
        return torch.cat([h_n[-2], h_n[-1]], dim=-1)

    def encode(self, motion: torch.Tensor, lengths: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """The context c [B, 2*units], the top layer's outputs at every step [B, T, 2*units] (zeros
        after each end) and their mask [B, T] (True at real steps), for attention."""
        memory, h_n = bidirectional_gru(self.rnn, motion, lengths)
        return torch.cat([h_n[-2], h_n[-1]], dim=-1), memory, length_mask(lengths.to(memory.device), memory.shape[1])


class WordDecoder(nn.Module):
    """Stacked GRU over [embedding of word t-1; c] (+ the progress, + the layer below), softmax over
    all layers' outputs.

    With ``progress_input`` each step also reads how far it is into a sequence of known length N
    (:func:`~m2l_l2m.models.phases.progress_features` of t tokens emitted: t / N, (N - t) / N), as
    the mixture-density decoder's progress input: the token model's N is the number of codes, the
    recording's in training, the duration head's prediction in generation. With ``count_input`` it
    also reads the phase of the count its sentence names, spread over N
    (:func:`~m2l_l2m.models.phases.count_phase_features`).
    """

    def __init__(self, cfg: M2LConfig, word_table: WordTable | None = None) -> None:
        """:param word_table: with ``cfg.word_vectors``, the pretrained vector of each word of the vocabulary."""
        super().__init__()
        self.cfg = cfg
        step_input = cfg.embedding_size + cfg.context_size + cfg.step_extras + cfg.fed_size
        mode, dropout = cfg.word_vectors_mode, cfg.word_vectors_dropout
        self.embedding = word_embedding(cfg.vocab_size, cfg.embedding_size, word_table, mode, dropout)
        self.layers = nn.ModuleList(
            nn.GRU(step_input + (cfg.decoder_units if i > 0 else 0), cfg.decoder_units, batch_first=True)
            for i in range(cfg.decoder_layers)
        )
        self.dropout = nn.Dropout(cfg.dropout)
        # with attention the output layer also reads the attended encoder outputs (Luong's
        # "attentional hidden state"), queried with the top layer's state
        self.attention = Attention(cfg.decoder_units, cfg.context_size, cfg.attention_kind) if cfg.attention else None
        attended = (cfg.context_size if cfg.attention else 0) + (COVERAGE_FEATURES if cfg.coverage else 0)
        self.output = nn.Linear(cfg.decoder_layers * cfg.decoder_units + attended, cfg.vocab_size)

    def initial_state(self, batch: int, device: torch.device) -> torch.Tensor:
        """[layers, B, units] zeros."""
        return torch.zeros(self.cfg.decoder_layers, batch, self.cfg.decoder_units, device=device)

    def memory(self, values: torch.Tensor, mask: torch.Tensor) -> Memory:
        """The attention's memory of encoder outputs [B, T, C] with mask [B, T]."""
        assert self.attention is not None
        return Memory(self.attention.keys(values), values, mask)

    def forward(
        self, words: torch.Tensor, context: torch.Tensor, state: torch.Tensor | None = None,
        memory: Memory | None = None, totals: torch.Tensor | None = None, counts: torch.Tensor | None = None,
        spans: torch.Tensor | None = None,
    ) -> tuple[torch.Tensor, torch.Tensor]:  # fmt: skip
        """Logits for the next word after each input word.

        :param words: [B, L] input ids (SOS w_1 ... for teacher forcing, or [B, 1] when decoding).
        :param context: [B, C] context vectors.
        :param state: [layers, B, units] hidden states, zeros when None.
        :param memory: the encoder outputs to attend to (needed with attention).
        :param totals: [B] each sequence's length N without SOS and EOS (needed with the progress
            input; input i has emitted i tokens).
        :param counts: [B] each sentence's named count, 0 where none (needed with the count input).
        :param spans: [B, 2] the steps where each sequence's action starts and ends (needed with the
            span input; :func:`~m2l_l2m.models.phases.action_span`).
        :return: (logits [B, L, V], new state [layers, B, units]).
        """
        if self.attention is not None and memory is None:
            raise ValueError("a decoder with attention needs the encoder's outputs (memory)")
        if self.cfg.input_feeding:
            outputs, states, attended, weights = self.fed_layers(words, context, state, memory, totals, counts, spans)
            outputs.append(attended)
        else:
            outputs, states = self._layers(words, context, state, totals, counts, spans)
        if self.attention is not None and not self.cfg.input_feeding:
            attended, weights = self.attention(outputs[-1], memory.keys, memory.values, memory.mask)
            outputs.append(attended)
        if self.cfg.coverage:
            outputs.append(coverage_features(weights, memory.mask))
        logits = self.output(torch.cat(outputs, dim=-1))
        return logits, states

    def _layers(
        self, words: torch.Tensor, context: torch.Tensor, state: torch.Tensor | None, totals: torch.Tensor | None,
        counts: torch.Tensor | None, spans: torch.Tensor | None = None,
    ) -> tuple[list[torch.Tensor], torch.Tensor]:  # fmt: skip
        """Each layer's outputs [B, L, units] (after dropout) and the new state [layers, B, units]."""
        if state is None:
            state = self.initial_state(words.shape[0], words.device)
        step_input = self._step_input(words, context, totals, counts, spans)
        outputs, states, below = [], [], None
        for i, layer in enumerate(self.layers):
            x = step_input if below is None else torch.cat([step_input, below], dim=-1)
            out, h = layer(x, state[i : i + 1])
            below = self.dropout(out)
            outputs.append(below)
            states.append(h)
        return outputs, torch.cat(states, dim=0)

    def fed_layers(
        self, words: torch.Tensor, context: torch.Tensor, state: torch.Tensor | None, memory: Memory,
        totals: torch.Tensor | None = None, counts: torch.Tensor | None = None, spans: torch.Tensor | None = None,
    ) -> tuple[list[torch.Tensor], torch.Tensor, torch.Tensor, torch.Tensor]:  # fmt: skip
        """With input feeding: each layer's outputs [B, L, units], the new state, the attended
        outputs [B, L, C] and the weights [B, L, T] (:func:`~m2l_l2m.models.input_feeding.input_fed_layers`)."""
        if state is None:
            state = self.initial_state(words.shape[0], words.device)
        step_input = self._step_input(words, context, totals, counts, spans)
        return input_fed_layers(self.layers, self.dropout, self.attention, step_input, state, memory)

    def _step_input(
        self, words: torch.Tensor, context: torch.Tensor, totals: torch.Tensor | None, counts: torch.Tensor | None,
        spans: torch.Tensor | None,
    ) -> torch.Tensor:  # fmt: skip
        """[B, L, I] every step's input but the fed vector: the word's embedding (after dropout),
        the context and the phase inputs."""
        b, steps = words.shape
        parts = [self.dropout(self.embedding(words)), context.unsqueeze(1).expand(b, steps, context.shape[-1])]
        if self.cfg.step_extras:
            if totals is None:
                raise ValueError("a decoder with the progress input needs each sequence's length (totals)")
            emitted = torch.arange(steps, device=words.device, dtype=context.dtype)[None, :].expand(b, steps)
            per_step = lambda t: None if t is None else t.to(context)[:, None].expand(b, steps)  # noqa: E731
            span = None if spans is None else spans.to(context)[:, None, :].expand(b, steps, 2)
            parts.append(phase_inputs(self.cfg, emitted, per_step(totals), per_step(counts), span))
        return torch.cat(parts, dim=-1)

    def start(self, context: torch.Tensor, memory: Memory | None = None) -> DecodingState:
        """The search's state of B rows with context [B, C] (and, with attention, their memory).

        The input projection of a GRU layer splits into parts for the token embedding, the context
        and the layer below; the first two are computed once here (per vocabulary entry and per row)
        instead of at every step, which makes beam decoding about a third cheaper.
        """
        e, c = self.cfg.embedding_size, self.cfg.context_size
        embedding = embedding_table(self.embedding, self.cfg.vocab_size)
        token_proj, context_proj = [], []
        for layer in self.layers:
            w = layer.weight_ih_l0
            token_proj.append(torch.addmm(layer.bias_ih_l0, embedding, w[:, :e].t()))
            context_proj.append(context @ w[:, e : e + c].t())
        hidden = self.initial_state(context.shape[0], context.device)
        fed = context.new_zeros(context.shape[0], c) if self.cfg.input_feeding else None
        coverage = self.cfg.coverage and memory is not None
        looked = torch.zeros_like(memory.mask, dtype=context.dtype) if coverage else None
        return DecodingState(hidden, torch.stack(context_proj), token_proj, memory, fed=fed, coverage=looked)

    def with_totals(
        self, state: DecodingState, totals: torch.Tensor, counts: torch.Tensor | None = None,
        spans: torch.Tensor | None = None,
    ) -> DecodingState:  # fmt: skip
        """A state from :meth:`start` whose rows [N] go towards ``totals`` [N] tokens (the progress
        input's N; float, need not be whole), with the sentences' named ``counts`` [N] (0: none;
        for the count input) and the action's ``spans`` [N, 2] (for the span input): nothing
        emitted yet."""
        totals = totals.to(state.hidden)
        counts = None if counts is None else counts.to(state.hidden)
        spans = None if spans is None else spans.to(state.hidden)
        return state._replace(elapsed=torch.zeros_like(totals), total=totals, counts=counts, span=spans)

    def step(self, tokens: torch.Tensor, state: DecodingState) -> tuple[torch.Tensor, DecodingState]:
        """One step of the search (no dropout): log-probabilities [N, V] of the token after ``tokens`` [N]."""
        hidden, context_proj, token_proj, memory = state[:4]
        units, extra = self.cfg.decoder_units, self.cfg.step_extras
        start = self.cfg.embedding_size + self.cfg.context_size
        extras = None
        if extra:
            if state.total is None:
                raise ValueError("a decoder with the progress input needs its state's totals (with_totals)")
            extras = phase_inputs(self.cfg, state.elapsed, state.total, state.counts, state.span)
        new_hidden, below = [], None
        for i, layer in enumerate(self.layers):
            gi = token_proj[i].index_select(0, tokens) + context_proj[i]
            if extras is not None:
                gi = gi + extras @ layer.weight_ih_l0[:, start : start + extra].t()
            if state.fed is not None:
                gi = gi + state.fed @ layer.weight_ih_l0[:, start + extra : start + extra + self.cfg.fed_size].t()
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
        features, attended, looked = new_hidden, None, None
        if memory is not None:
            attended, weights = self.attention(below, memory.keys, memory.values, memory.mask)
            features = [*new_hidden, attended]
            if state.coverage is not None:
                novelty, looked = coverage_step(weights, state.coverage, memory.mask)
                features.append(novelty)
        logits = self.output(torch.cat(features, dim=-1))
        elapsed = None if state.elapsed is None else state.elapsed + 1
        new_state = DecodingState(torch.stack(new_hidden), context_proj, token_proj, memory, elapsed, state.total,
                                  state.counts, state.span, attended if state.fed is not None else None,
                                  looked)  # fmt: skip
        return torch.log_softmax(logits.float(), dim=-1), new_state


class MotionToLanguage(nn.Module):
    """The motion-to-language model of the paper (figure 2a)."""

    def __init__(self, cfg: M2LConfig, word_table: WordTable | None = None) -> None:
        super().__init__()
        if (cfg.word_vectors is None) != (word_table is None):
            raise ValueError("model.net.word_vectors and the word table come together (one is missing)")
        self.cfg = cfg
        self.encoder = MotionEncoder(cfg)
        self.decoder = WordDecoder(cfg, word_table)
        self.step_head = build_step_head(cfg)
        self.kind_context = KindContext(cfg.step_kinds, cfg.context_size) if cfg.step_kind_context else None

    def forward(self, motion: torch.Tensor, motion_lengths: torch.Tensor, words_in: torch.Tensor) -> torch.Tensor:
        """Teacher-forced logits [B, L, V] for ``words_in`` [B, L] (SOS w_1 ... w_{L-1})."""
        return self.teacher_forced(motion, motion_lengths, words_in)[0]

    def teacher_forced(
        self, motion: torch.Tensor, motion_lengths: torch.Tensor, words_in: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor | None]:
        """Logits [B, L, V] for ``words_in`` and, with the step head, its logits: [B, T] that a step
        starts at each frame (:mod:`~m2l_l2m.models.step_boundaries`) or [B, T, K] of each frame's
        kind (:mod:`~m2l_l2m.models.step_kinds`)."""
        if self.decoder.attention is None and self.step_head is None:
            return self.decoder(words_in, self.encoder(motion, motion_lengths))[0], None
        context, values, mask, head = self.encode(motion, motion_lengths, with_head=True)
        memory = self.decoder.memory(values, mask) if self.decoder.attention is not None else None
        return self.decoder(words_in, context, memory=memory)[0], head

    def encode(
        self, motion: torch.Tensor, motion_lengths: torch.Tensor, with_head: bool = False
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor | None]:
        """The context [B, C] (with ``step_kind_context``, told the head's kinds), the encoder's
        outputs [B, T, C], their mask [B, T] and the step head's outputs (None without a head, and
        unless ``with_head`` or the context needs them: decoding does not run the head)."""
        context, values, mask = self.encoder.encode(motion, motion_lengths)
        needed = with_head or self.kind_context is not None
        head = self.step_head(values, motion, motion_lengths) if self.step_head is not None and needed else None
        if self.kind_context is not None:
            context = self.kind_context(context, head, mask)
        return context, values, mask, head

    @torch.no_grad()
    def attention_weights(
        self, motion: torch.Tensor, motion_lengths: torch.Tensor, words_in: torch.Tensor
    ) -> torch.Tensor:
        """Where the decoder looks while reading ``words_in`` [B, L] (SOS w_1 ...): weights [B, L, T]
        over the motion's steps, zero after each motion's end (row t: while predicting word t+1).

        :raises ValueError: for a model without attention.
        """
        if self.decoder.attention is None:
            raise ValueError("this model has no attention (model.net.attention=false)")
        context, values, mask, _ = self.encode(motion, motion_lengths)
        memory = self.decoder.memory(values, mask)
        if self.cfg.input_feeding:
            return self.decoder.fed_layers(words_in, context, None, memory)[3]
        outputs, _ = self.decoder._layers(words_in, context, None, None, None)
        return self.decoder.attention(outputs[-1], memory.keys, memory.values, memory.mask)[1]

    def step(self, tokens: torch.Tensor, state: DecodingState) -> tuple[torch.Tensor, DecodingState]:
        """One decoding step (inference: no dropout): log-probabilities [N, V] of the word after ``tokens`` [N].

        :param state: from :meth:`initial_state`.
        """
        return self.decoder.step(tokens, state)

    def initial_state(self, motion: torch.Tensor, motion_lengths: torch.Tensor) -> DecodingState:
        """Decoding state after encoding ([B] rows)."""
        if self.decoder.attention is None and self.kind_context is None:
            return self.decoder.start(self.encoder(motion, motion_lengths))
        context, values, mask, _ = self.encode(motion, motion_lengths)
        memory = self.decoder.memory(values, mask) if self.decoder.attention is not None else None
        return self.decoder.start(context, memory)
