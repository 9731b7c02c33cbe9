"""Guo et al.'s published evaluator as the protocol's judge: their weights, their word vectors and
their way of reading a sentence (``utils/word_vectorizer.py``), with nothing unpickled.

What a user has from their release, and what is read:

- ``finest.tar`` (``checkpoints/kit/text_mot_match/model/``): read with ``torch.load(weights_only=True)``,
  which loads tensors and plain containers only; a file that needs more is refused;
- the GloVe vectors ``our_vab_data.npy`` (a plain array, read) with the word list: their
  ``our_vab_words.pkl`` / ``our_vab_idx.pkl`` are pickles, so they are refused with the one-line
  command that turns them, where the user trusts them, into ``our_vab_words.txt`` (one word a line,
  line i the vector of row i);
- the features' statistics: ``mean.npy``/``std.npy`` (or ``Mean.npy``/``Std.npy``) beside the
  checkpoint or in a ``meta/`` folder next to it; else those the generator was trained with.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from m2l_l2m.checkpoints import CheckpointError
from m2l_l2m.data.humanml3d import read_array
from m2l_l2m.data.humanml3d_features import feature_names
from m2l_l2m.data.motion import NormStats
from m2l_l2m.data.root import MotionLayout
from m2l_l2m.models.published_evaluator import PublishedEvaluator, PublishedEvaluatorConfig

POS_INDEX = {"VERB": 0, "NOUN": 1, "DET": 2, "ADP": 3, "NUM": 4, "AUX": 5, "PRON": 6, "ADJ": 7, "ADV": 8,
             "Loc_VIP": 9, "Body_VIP": 10, "Obj_VIP": 11, "Act_VIP": 12, "Desc_VIP": 13, "OTHER": 14}  # fmt: skip
VIP_WORDS = {
    "Loc_VIP": ("left", "right", "clockwise", "counterclockwise", "anticlockwise", "forward", "back", "backward",
                "up", "down", "straight", "curve"),
    "Body_VIP": ("arm", "chin", "foot", "feet", "face", "hand", "mouth", "leg", "waist", "eye", "knee", "shoulder",
                 "thigh"),
    "Obj_VIP": ("stair", "dumbbell", "chair", "window", "floor", "car", "ball", "handrail", "baseball", "basketball"),
    "Act_VIP": ("walk", "run", "swing", "pick", "bring", "kick", "put", "squat", "throw", "hop", "dance", "jump",
                "turn", "stumble", "stop", "sit", "lift", "lower", "raise", "wash", "stand", "kneel", "stroll",
                "rub", "bend", "balance", "flap", "jog", "shuffle", "lean", "rotate", "spin", "spread", "climb"),
    "Desc_VIP": ("slowly", "carefully", "fast", "careful", "slow", "quickly", "happy", "angry", "sad", "happily",
                 "angrily", "sadly"),
}  # fmt: skip
"""Words whose part of speech Guo et al. replace by a category of their own."""
MAX_TEXT_LENGTH = 20
CHECKPOINT_NAMES = ("finest.tar", "text_mot_match/model/finest.tar")
CONVERT_WORDS = ("python -c \"import pickle; idx = pickle.load(open('our_vab_idx.pkl', 'rb')); "
                 "print(chr(10).join(sorted(idx, key=idx.get)))\" > our_vab_words.txt")  # fmt: skip


class WordVectors:
    """GloVe vectors by word, read from ``<prefix>_data.npy`` and ``<prefix>_words.txt``.

    :raises ValueError: when only the pickled word files are there (with the command that converts them),
        or the list and the array disagree in length.
    """

    def __init__(self, folder: str | Path, prefix: str = "our_vab") -> None:
        folder = Path(folder)
        words_file = folder / f"{prefix}_words.txt"
        if not words_file.is_file():
            pickled = [p.name for p in (folder / f"{prefix}_words.pkl", folder / f"{prefix}_idx.pkl") if p.is_file()]
            found = (
                f"only {', '.join(pickled)}, which would need unpickling (it can run code)" if pickled else "nothing"
            )
            raise CheckpointError(f"{words_file} not found ({found}); where you trust the files, convert them once, "
                             f"in {folder}: {CONVERT_WORDS}")  # fmt: skip
        self.vectors = read_array(folder / f"{prefix}_data.npy", ndim=2)
        words = words_file.read_text(encoding="utf-8").splitlines()
        if len(words) != len(self.vectors):
            raise CheckpointError(f"{words_file} lists {len(words)} words but {prefix}_data.npy holds "
                                  f"{len(self.vectors)} vectors")  # fmt: skip
        self.index = {w: i for i, w in enumerate(words)}
        if "unk" not in self.index:
            raise CheckpointError(f"{words_file} has no 'unk' word, which stands for every unknown one")

    def token(self, token: str) -> tuple[np.ndarray, np.ndarray]:
        """One ``word/POS`` token -> (word vector [300], POS one-hot [15]), as their ``WordVectorizer``."""
        word, _, pos = token.rpartition("/") if "/" in token else (token, "", "OTHER")
        pos_vec = np.zeros(len(POS_INDEX), np.float32)
        if word in self.index:
            vip = next((key for key, words in VIP_WORDS.items() if word in words), None)
            pos_vec[POS_INDEX.get(vip or pos, POS_INDEX["OTHER"])] = 1.0
            return self.vectors[self.index[word]], pos_vec
        pos_vec[POS_INDEX["OTHER"]] = 1.0
        return self.vectors[self.index["unk"]], pos_vec

    def sentence(self, tokens: list[str]) -> tuple[np.ndarray, np.ndarray, int]:
        """``sos``, at most 20 tokens, ``eos``, padded with ``unk`` to 22: ([22, 300], [22, 15], length)."""
        tokens = ["sos/OTHER", *tokens[:MAX_TEXT_LENGTH], "eos/OTHER"]
        length = len(tokens)
        tokens += ["unk/OTHER"] * (MAX_TEXT_LENGTH + 2 - length)
        words, pos = zip(*(self.token(t) for t in tokens), strict=True)
        return np.stack(words), np.stack(pos), length


class PublishedJudge(nn.Module):
    """The protocol's judge over Guo et al.'s evaluator: sentences and feature motions to embeddings.

    :ivar layout: the features it reads (Guo's names for ``motion_features`` columns).
    :ivar norm: the z-scoring it expects.
    :ivar tokens: normalised sentence -> its ``word/POS`` tokens, where the corpus kept them (the
        HumanML3D layout's captions); other sentences are read word by word with POS ``OTHER``.
    """

    def __init__(self, model: PublishedEvaluator, words: WordVectors, norm: NormStats) -> None:
        super().__init__()
        self.model, self.words, self.norm = model, words, norm
        self.layout = MotionLayout(feature_names(model.config.motion_features))
        self.tokens: dict[str, list[str]] = {}

    def embed_sentences(self, texts: list[str]) -> torch.Tensor:
        """[B] sentences -> [B, E]."""
        device = next(self.parameters()).device
        encoded = [self.words.sentence(self.tokens.get(t) or [f"{w}/OTHER" for w in t.split()]) for t in texts]
        words = torch.as_tensor(np.stack([e[0] for e in encoded]), device=device)
        pos = torch.as_tensor(np.stack([e[1] for e in encoded]), device=device)
        lengths = torch.tensor([e[2] for e in encoded])
        return self.model.embed_texts(words, pos, lengths)

    def embed_motions(self, frames: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """[B, T, F (+ the active flag)] in this judge's z-scores, [B] lengths -> [B, E]."""
        return self.model.embed_motions(frames[..., : self.layout.width], lengths)


def find_checkpoint(path: str | Path) -> Path | None:
    """``finest.tar`` at ``path`` or under it (their folder layout), or None when it is not one."""
    path = Path(path)
    if path.is_file():
        return path if path.suffix == ".tar" else None
    return next((path / n for n in CHECKPOINT_NAMES if (path / n).is_file()), None)


def _statistics(checkpoint: Path, width: int) -> NormStats | None:
    for folder in (checkpoint.parent, checkpoint.parent / "meta", checkpoint.parent.parent / "meta"):
        for mean, std in (("mean.npy", "std.npy"), ("Mean.npy", "Std.npy")):
            if (folder / mean).is_file() and (folder / std).is_file():
                return NormStats(read_array(folder / mean, 1, width), read_array(folder / std, 1, width))
    return None


def load_published_judge(path: str | Path, word_vectors: str | Path | None, fallback_norm: NormStats | None,
                         device: torch.device) -> PublishedJudge:  # fmt: skip
    """Their checkpoint (a ``finest.tar`` or a folder holding one), their word vectors, statistics.

    :raises ValueError: for a checkpoint that needs unpickling, lacks an encoder, or whose weights do
        not fit the architecture; for missing word vectors or statistics.
    """
    checkpoint = find_checkpoint(path)
    if checkpoint is None:
        raise CheckpointError(f"{path}: no finest.tar of Guo et al.'s evaluator there")
    try:
        state: Any = torch.load(checkpoint, map_location="cpu", weights_only=True)
    except Exception as err:  # weights_only refuses anything but tensors and plain containers
        raise CheckpointError(f"{checkpoint}: not a weights-only checkpoint, refused ({type(err).__name__}: "
                         f"{str(err).splitlines()[0]})") from err  # fmt: skip
    parts = ("text_encoder", "movement_encoder", "motion_encoder")
    missing = [p for p in parts if not isinstance(state, dict) or p not in state]
    if missing:
        raise CheckpointError(f"{checkpoint}: no {', '.join(missing)} in it (is it text_mot_match/model/finest.tar?)")
    width = int(state["movement_encoder"]["main.0.weight"].shape[1]) + 4
    model = PublishedEvaluator(PublishedEvaluatorConfig(motion_features=width))
    for part in parts:
        try:
            getattr(model, part).load_state_dict(state[part])
        except RuntimeError as err:
            raise CheckpointError(
                f"{checkpoint}: {part} does not fit the architecture: {str(err).splitlines()[0]}"
            ) from err
    if word_vectors is None:
        raise CheckpointError("the published evaluator needs its word vectors: protocol.word_vectors=<folder with "
                         "our_vab_data.npy and our_vab_words.txt>")  # fmt: skip
    norm = _statistics(checkpoint, width) or fallback_norm
    if norm is None:
        raise CheckpointError(
            f"{checkpoint}: no mean.npy/std.npy beside it or in meta/, and no statistics to fall back on"
        )
    return PublishedJudge(model, WordVectors(word_vectors), norm).to(device).eval()
