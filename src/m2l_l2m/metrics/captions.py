"""Caption metrics of motion-to-text papers (TM2T and after): BLEU@1, BLEU@4, ROUGE-L and CIDEr-D
of the rank-1 description against all references of its motion.

BLEU and ROUGE-L are torchmetrics'. CIDEr-D is written here after the coco-caption reference
implementation (``pycocoevalcap/cider/cider_scorer.py``, Vedantam et al., CVPR 2015), whose only
packaged form carries 100 MB of Java archives: n-grams 1-4, tf-idf weights with document frequencies
from the references of the evaluated corpus, the candidate's weights clipped to the reference's,
a Gaussian penalty on the length difference (sigma 6; the length is the number of bigrams, as
there), averaged over n and over the references, times 10.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence

from torchmetrics.text.rouge import ROUGEScore

from m2l_l2m.metrics.bleu import corpus_bleu

NGram = tuple[str, ...]


def ngram_counts(sentence: str, n: int = 4) -> Counter[NGram]:
    """Counts of the 1..n-grams of a whitespace-tokenised sentence."""
    words = sentence.split()
    return Counter(tuple(words[i : i + k]) for k in range(1, n + 1) for i in range(len(words) - k + 1))


def _tfidf(
    counts: Counter[NGram], df: Counter[NGram], log_docs: float, n: int
) -> tuple[list[dict[NGram, float]], list[float], int]:
    """Per n-gram order: tf-idf weights, their norm; and the length (the bigram count, as coco-caption)."""
    vectors: list[dict[NGram, float]] = [{} for _ in range(n)]
    norms = [0.0] * n
    for gram, tf in counts.items():
        order = len(gram) - 1
        weight = tf * (log_docs - math.log(max(1.0, df[gram])))
        vectors[order][gram] = weight
        norms[order] += weight * weight
    length = sum(tf for gram, tf in counts.items() if len(gram) == 2)
    return vectors, [math.sqrt(v) for v in norms], length


def cider_d_scores(
    candidates: Sequence[str], references: Sequence[Sequence[str]], n: int = 4, sigma: float = 6.0
) -> list[float]:
    """CIDEr-D of each candidate against its references (document frequencies over all items' references).

    :raises ValueError: when the lists differ in length or an item has no reference.
    """
    if len(candidates) != len(references):
        raise ValueError(f"{len(candidates)} candidates for {len(references)} reference lists")
    if any(len(refs) == 0 for refs in references):
        raise ValueError("CIDEr-D needs at least one reference per candidate")
    ref_counts = [[ngram_counts(r, n) for r in refs] for refs in references]
    df: Counter[NGram] = Counter()
    for counts in ref_counts:
        df.update({gram for c in counts for gram in c})  # each item counts an n-gram once
    log_docs = math.log(float(len(candidates))) if candidates else 0.0
    scores = []
    for candidate, counts in zip(candidates, ref_counts, strict=True):
        vec, norm, length = _tfidf(ngram_counts(candidate, n), df, log_docs, n)
        total = 0.0
        for ref in counts:
            vec_ref, norm_ref, length_ref = _tfidf(ref, df, log_docs, n)
            penalty = math.exp(-((length - length_ref) ** 2) / (2 * sigma**2))
            for order in range(n):
                ref_weights = vec_ref[order]
                dot = sum(min(w, ref_weights.get(g, 0.0)) * ref_weights.get(g, 0.0) for g, w in vec[order].items())
                if norm[order] and norm_ref[order]:
                    dot /= norm[order] * norm_ref[order]
                total += dot * penalty
        scores.append(10.0 * total / n / len(counts))
    return scores


def cider_d(candidates: Sequence[str], references: Sequence[Sequence[str]]) -> float:
    """Corpus CIDEr-D: the mean of :func:`cider_d_scores` (0 for no candidates)."""
    scores = cider_d_scores(candidates, references)
    return sum(scores) / len(scores) if scores else 0.0


def rouge_l(candidates: Sequence[str], references: Sequence[Sequence[str]]) -> float:
    """Mean ROUGE-L F-measure, each candidate scored against its best reference (torchmetrics)."""
    if not candidates:
        return 0.0
    metric = ROUGEScore(rouge_keys=("rougeL",), accumulate="best")
    return float(metric(list(candidates), [list(r) for r in references])["rougeL_fmeasure"])


def caption_metrics(candidates: Sequence[str], references: Sequence[Sequence[str]]) -> dict[str, float]:
    """BLEU@1, BLEU@4, ROUGE-L and CIDEr-D of one candidate per item against all its references."""
    return {
        "bleu1": corpus_bleu(candidates, references, n_gram=1),
        "bleu4": corpus_bleu(candidates, references, n_gram=4),
        "rouge_l": rouge_l(candidates, references),
        "cider": cider_d(candidates, references),
    }
