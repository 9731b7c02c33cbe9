"""Language to motion over motion tokens: the paper's layer-normalised sentence encoder and the
motion-to-language model's discrete decoder (:class:`~m2l_l2m.models.m2l.WordDecoder`) with the
tokenizer's codes as its vocabulary. Plain ``torch.nn``.

Token ids: ``PAD`` 0, ``SOS`` 1, ``EOS`` 2 (as for words), then code ``c`` is token ``c + 3``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import NamedTuple

import torch
from torch import nn

from m2l_l2m.data.text import EOS_ID, PAD_ID, SOS_ID, UNK_ID
from m2l_l2m.errors import ConfigError
from m2l_l2m.models.attention import ATTENTION_KINDS
from m2l_l2m.models.decoding_state import DecodingState
from m2l_l2m.models.l2m import L2MConfig, SentenceEncoder
from m2l_l2m.models.m2l import M2LConfig, WordDecoder
from m2l_l2m.models.phases import paced_counts
from m2l_l2m.models.retired import RETIRED_IN, drop_retired
from m2l_l2m.models.word_embedding import WordTable, check_word_vector_options

CODE_OFFSET = 3
"""Token id of code 0: after PAD, SOS and EOS."""
COUNT_HEAD_FEATURES = 2
"""What the heads read of the named count with ``count_heads``: log(1 + count) and whether one is named."""

RETIRED_OPTIONS = {"heads_encoder": False, "pace_detached": False, "guidance_dropout": 0.0}
"""``model.net`` options measured without a gain (docs/models.md, "Retired options"), with the value at
which each did nothing: what older checkpoints hold."""


@dataclass(frozen=True)
class TokenL2MConfig:
    """Sizes of the token model (``model.net``): the sentence encoder's are the paper's table 1."""

    vocab_size: int  # words
    codes: int  # the tokenizer's codebook size
    encoder_layers: int = 2
    encoder_units: int = 64  # per direction, layer-normalised
    embedding_size: int = 64  # words
    encoder_dropout: float = 0.1
    decoder_layers: int = 2
    decoder_units: int = 256
    token_embedding_size: int = 64
    decoder_dropout: float = 0.2
    attention: bool = False  # the decoder's output also reads the attended words
    attention_kind: str = "luong"
    posture_features: int = 0  # F of the tokenizer's posture (each motion's mean frame); 0: none
    posture_units: int = 256  # the hidden layer of the posture head and of the duration head
    duration_head: bool = True  # predict the motion's log token count from the sentence context
    progress_input: bool = False  # the decoder reads how far it is into the motion's codes (needs duration_head)
    count_input: bool = False  # ... and the phase of the count the sentence names (needs progress_input)
    span_input: bool = False  # ... that phase over the action alone, a head predicting its span (needs count_input)
    pace_input: bool = False  # ... where no count is named, the motion's own period's cycles (needs span_input)
    word_vectors: str | None = None  # pretrained word vectors in the sentence encoder (glove-6b-50d); None: learned
    word_vectors_mode: str = "frozen"  # frozen | fine_tuned | hybrid
    word_vectors_dropout: float = 0.05  # hybrid: the share of training words read without their learned part
    word_vectors_limit: int = 200_000  # the vectors' most frequent words added to the input vocabulary
    word_dropout: float = 0.0  # the share of a training sentence's words the encoder reads as UNK
    hide_counts: bool = False  # the encoder reads the count's words as UNK (the count reaches it by count_input)
    count_heads: bool = False  # the posture, duration, rest and pace heads also read the named count
    count_word_dropout: float = 0.0  # in training, the share of sentences whose count words the encoder reads as UNK

    def __post_init__(self) -> None:
        check_word_vector_options(self.word_vectors_mode)
        if self.hide_counts and not self.count_input:
            raise ConfigError("model.net.hide_counts needs model.net.count_input (else the count reaches nothing)")
        if not 0.0 <= self.count_word_dropout < 1.0:
            raise ConfigError(f"model.net.count_word_dropout must be in [0, 1), got {self.count_word_dropout}")
        if self.count_word_dropout > 0 and not self.count_input:
            raise ConfigError(
                "model.net.count_word_dropout needs model.net.count_input (else the count reaches nothing)"
            )
        if self.count_heads and not self.count_input:
            raise ConfigError("model.net.count_heads needs model.net.count_input (the heads read its count)")
        if self.attention_kind not in ATTENTION_KINDS:
            raise ConfigError(f"model.net.attention_kind must be one of {', '.join(ATTENTION_KINDS)}, "
                             f"got {self.attention_kind!r}")  # fmt: skip
        for name in ("codes", "encoder_units", "decoder_units", "decoder_layers", "encoder_layers"):
            if getattr(self, name) < 1:
                raise ConfigError(f"model.net.{name} must be positive, got {getattr(self, name)}")
        if self.progress_input and not self.duration_head:
            raise ConfigError("model.net.progress_input needs model.net.duration_head (generation needs a length)")
        if self.count_input and not self.progress_input:
            raise ConfigError("model.net.count_input needs model.net.progress_input (both pace by the length)")
        if self.span_input and not self.count_input:
            raise ConfigError("model.net.span_input needs model.net.count_input (it places the count's phase)")
        if self.pace_input and not self.span_input:
            raise ConfigError("model.net.pace_input needs model.net.span_input (its cycles fill the action's span)")

    @property
    def token_vocab_size(self) -> int:
        return self.codes + CODE_OFFSET

    def sentence_config(self) -> L2MConfig:
        """The sentence encoder's sizes, as the mixture-density model's."""
        return L2MConfig(vocab_size=self.vocab_size, encoder_layers=self.encoder_layers,
                         encoder_units=self.encoder_units, embedding_size=self.embedding_size,
                         dropout=self.encoder_dropout, word_vectors=self.word_vectors,
                         word_vectors_mode=self.word_vectors_mode, word_vectors_limit=self.word_vectors_limit,
                         word_vectors_dropout=self.word_vectors_dropout,
                         word_dropout=self.word_dropout)  # fmt: skip

    def decoder_config(self) -> M2LConfig:
        """The discrete decoder's sizes, as motion to language's with the tokens as vocabulary."""
        return M2LConfig(vocab_size=self.token_vocab_size, encoder_units=self.encoder_units,
                         decoder_layers=self.decoder_layers, decoder_units=self.decoder_units,
                         embedding_size=self.token_embedding_size, dropout=self.decoder_dropout,
                         attention=self.attention, attention_kind=self.attention_kind,
                         progress_input=self.progress_input, count_input=self.count_input,
                         span_input=self.span_input)  # fmt: skip

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_options(cls, **net: object) -> TokenL2MConfig:
        """From ``model.net`` (or a checkpoint's): retired options dropped where they hold their
        neutral value, refused otherwise."""
        return cls(**drop_retired(net, RETIRED_OPTIONS, "model.net.", RETIRED_IN))


def code_sequences(codes: torch.Tensor, lengths: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Tokenizer codes [B, N] with [B] counts -> token sequences [B, N + 2] (SOS, codes + 3, EOS,
    then PAD) and their lengths [B] (SOS and EOS included)."""
    b, n = codes.shape
    steps = torch.arange(n + 2, device=codes.device)[None, :]
    tokens = torch.full((b, n + 2), PAD_ID, dtype=torch.long, device=codes.device)
    tokens[:, 0] = SOS_ID
    inner = (steps[:, 1:-1] <= lengths[:, None]).expand(b, n)
    tokens[:, 1:-1] = torch.where(inner, codes + CODE_OFFSET, tokens[:, 1:-1])
    tokens.scatter_(1, (lengths + 1)[:, None], EOS_ID)
    return tokens, lengths + 2


def tokens_to_codes(
    tokens: torch.Tensor, lengths: torch.Tensor, finished: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor]:
    """Searched tokens [N, L] (EOS included where ``finished`` [N]) with [N] lengths -> codes [N, L]
    (0 after each end) and counts [N] (at least 1: an empty motion decodes to one code)."""
    counts = (lengths - finished.long()).clamp(min=1)
    real = torch.arange(tokens.shape[1], device=tokens.device)[None, :] < counts[:, None]
    codes = (tokens - CODE_OFFSET).clamp(min=0) * real
    return codes, counts


class TokenOutputs(NamedTuple):
    """The token model's teacher-forced outputs.

    :ivar logits: [B, L, V] over the next token.
    :ivar posture: [B, F] the motion's predicted mean frame, or None.
    :ivar log_count: [B] the predicted log number of codes, or None.
    :ivar rests: [B, 2] the predicted shares of the codes before the action and after it, or None.
    :ivar pace: [B, 2] the pace head's logit that the motion has a cycle and its log period in
        codes, or None.
    """

    logits: torch.Tensor
    posture: torch.Tensor | None
    log_count: torch.Tensor | None
    rests: torch.Tensor | None = None
    pace: torch.Tensor | None = None


def _head(inputs: int, units: int, outputs: int) -> nn.Sequential:
    """A small MLP from the sentence context."""
    return nn.Sequential(nn.Linear(inputs, units), nn.ReLU(), nn.Linear(units, outputs))


class TokenLanguageToMotion(nn.Module):
    """Sentence encoder and discrete token decoder.

    :param count_lexicon: with ``cfg.count_input``, the word ids that name a count
        (:func:`~m2l_l2m.data.text.count_lexicon`), read by :meth:`named_counts`.
    :param word_table: with ``cfg.word_vectors``, the sentence encoder's pretrained vectors.
    """

    def __init__(self, cfg: TokenL2MConfig, count_lexicon: dict | None = None,
                 word_table: WordTable | None = None) -> None:  # fmt: skip
        super().__init__()
        self.cfg = cfg
        if cfg.count_input and count_lexicon is None:
            raise ConfigError("model.net.count_input needs the vocabulary's count words (count_lexicon)")
        adverbs, numbers = torch.zeros(cfg.vocab_size), torch.zeros(cfg.vocab_size)
        times = torch.zeros(cfg.vocab_size, dtype=torch.bool)
        for i, v in (count_lexicon or {}).get("adverbs", {}).items():
            adverbs[int(i)] = v
        for i, v in (count_lexicon or {}).get("numbers", {}).items():
            numbers[int(i)] = v
        times[list((count_lexicon or {}).get("times", []))] = True
        # derived from the vocabulary each time the model is built: not in the state dict
        self.register_buffer("count_adverbs", adverbs, persistent=False)
        self.register_buffer("count_numbers", numbers, persistent=False)
        self.register_buffer("count_times", times, persistent=False)
        self.encoder = SentenceEncoder(cfg.sentence_config(), word_table)
        self.decoder = WordDecoder(cfg.decoder_config())
        context = 2 * cfg.encoder_units + (COUNT_HEAD_FEATURES if cfg.count_heads else 0)
        self.posture = _head(context, cfg.posture_units, cfg.posture_features) if cfg.posture_features else None
        self.duration = _head(context, cfg.posture_units, 1) if cfg.duration_head else None
        self.rests = _head(context, cfg.posture_units, 2) if cfg.span_input else None
        self.pace = _head(context, cfg.posture_units, 2) if cfg.pace_input else None

    def forward(
        self, words: torch.Tensor, word_lengths: torch.Tensor, tokens_in: torch.Tensor,
        counts: torch.Tensor | None = None, spans: torch.Tensor | None = None, cycles: torch.Tensor | None = None,
    ) -> TokenOutputs:  # fmt: skip
        """Teacher-forced outputs for ``tokens_in`` [B, L] (SOS t_1 ... t_{L-1}) of motions of
        ``counts`` [B] codes (needed with the progress input) whose action spans the codes ``spans``
        [B, 2] (start, end; needed with the span input) and holds ``cycles`` [B] of their own period
        (0: none; :func:`~m2l_l2m.models.phases.action_cycles`, needed with the pace input)."""
        named = self.named_counts(words) if self.cfg.count_input else None
        if self.cfg.pace_input:
            if cycles is None:
                raise ValueError("a token model with the pace input needs each motion's cycles")
            named = paced_counts(named, cycles)
        memory, read = None, self.encoder_words(words)
        if self.decoder.attention is None:
            context = self.encoder(read, word_lengths)
        else:
            context, values, mask = self.encoder.encode(read, word_lengths)
            memory = self.decoder.memory(values, mask)
        logits = self.decoder(tokens_in, context, memory=memory, totals=counts, counts=named, spans=spans)[0]
        return TokenOutputs(logits, *self.predict(self.head_context(context, words)))

    def head_context(self, context: torch.Tensor, words: torch.Tensor) -> torch.Tensor:
        """What the heads read of B sentences [B, L]: their contexts [B, C], and with
        ``cfg.count_heads`` beside them the count each names [B, 2] (log(1 + count) and whether it
        names one; :meth:`named_counts`), so that the length and the span know the count even where
        the encoder does not (``cfg.hide_counts``)."""
        if not self.cfg.count_heads:
            return context
        named = self.named_counts(words).to(context)
        return torch.cat([context, torch.log1p(named)[:, None], (named > 0).to(context)[:, None]], dim=1)

    def predict(self, context: torch.Tensor) -> tuple[torch.Tensor | None, ...]:
        """From the heads' contexts [B, C] (:meth:`head_context`, as :meth:`initial_state` gives
        them): the motion's mean frame [B, F], its log token count [B], the shares of its codes at
        rest before and after the action [B, 2] (in (0, 1)) and the pace [B, 2]
        (:func:`cycles_from_pace`; each None without its head)."""
        posture = None if self.posture is None else self.posture(context)
        log_count = None if self.duration is None else self.duration(context)[:, 0]
        rests = None if self.rests is None else torch.sigmoid(self.rests(context))
        pace = None if self.pace is None else self.pace(context)
        return posture, log_count, rests, pace

    def initial_state(self, words: torch.Tensor, word_lengths: torch.Tensor) -> tuple[DecodingState, torch.Tensor]:
        """The search's state of B sentences, and the heads' contexts [B, C] (:meth:`head_context`, for
        :meth:`predict`).
        With the progress input the state still needs its totals (``decoder.with_totals``)."""
        read = self.encoder_words(words)
        if self.decoder.attention is None:
            context = self.encoder(read, word_lengths)
            state = self.decoder.start(context)
        else:
            context, values, mask = self.encoder.encode(read, word_lengths)
            state = self.decoder.start(context, self.decoder.memory(values, mask))
        return state, self.head_context(context, words)

    def encoder_words(self, words: torch.Tensor) -> torch.Tensor:
        """The word ids [B, L] the sentence encoder reads: ``words`` itself, or with
        ``cfg.hide_counts`` each count adverb ("twice") and each number before a "times" word
        ("three times", "4 reps") as UNK, in training and in generation alike, so that "3 times" and
        "three times" read the same and the count reaches the decoder by the count input alone; with
        ``cfg.count_word_dropout`` p, in training only, so for a share p of the sentences."""
        hiding = self.cfg.hide_counts or (self.training and self.cfg.count_word_dropout > 0)
        if not hiding:
            return words
        hidden = self.count_adverbs[words] > 0
        hidden[:, :-1] |= (self.count_numbers[words[:, :-1]] > 0) & self.count_times[words[:, 1:]]
        if not self.cfg.hide_counts:
            hidden &= torch.rand(words.shape[0], 1, device=words.device) < self.cfg.count_word_dropout
        return words.masked_fill(hidden, UNK_ID)

    def named_counts(self, words: torch.Tensor) -> torch.Tensor:
        """The count each sentence [B, L] (word ids) names, as :func:`~m2l_l2m.data.text.named_count`
        reads it from its words: [B] float, 0 where it names none."""
        candidates = self.count_adverbs[words]
        before_times = self.count_numbers[words[:, :-1]] * self.count_times[words[:, 1:]]  # at "times"
        candidates[:, 1:] = torch.where(candidates[:, 1:] > 0, candidates[:, 1:], before_times)
        first = (candidates > 0).int().argmax(dim=1, keepdim=True)  # the first from the left
        return candidates.gather(1, first)[:, 0]

    def step(self, tokens: torch.Tensor, state: DecodingState) -> tuple[torch.Tensor, DecodingState]:
        """Log-probabilities [N, V] of the token after ``tokens`` [N]."""
        return self.decoder.step(tokens, state)
