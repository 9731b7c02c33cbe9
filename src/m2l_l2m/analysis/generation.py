"""Why language to motion does (not) follow its sentence: the diagnostics of ``m2l analyze generation``.

For a language-to-motion checkpoint on one split:

- per kind, generated (rank 1) vs recorded duration, temporal std, mean |velocity| and dominant
  frequency of the kind's moving joints (:func:`~m2l_l2m.metrics.motion_stats.compare_by_kind`);
- the context swap: the teacher-forced log likelihood per active frame with each sentence's own
  context and with another sentence's (if they barely differ, the decoder ignores the sentence);
- the mirror swap: the same with the sentence's sides and directions swapped ("left" for "right",
  "backward" for "forward", ...), over the sentences that name one: does the decoder use those words?
- teacher-forced vs free-running error over time: RMSE of the mixture's most likely mean given the
  recorded past, and of the generated rank-1 motion, against the recorded motion, per second;
- the independent kind judge (:mod:`m2l_l2m.metrics.kind_judge`) on the generated motions;
- pictures: per kind the moving joints of a recorded motion and of the motion generated for one of
  its sentences; the error over time.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

from m2l_l2m.analysis.figures import pyplot, save_figure
from m2l_l2m.data.datamodule import MotionLanguageDataModule
from m2l_l2m.data.mirror import MIRROR_WORDS
from m2l_l2m.decoding.generate import ranked_joints
from m2l_l2m.errors import UsageError
from m2l_l2m.evaluation.kind_judging import recorded_motions, train_kind_judge
from m2l_l2m.metrics.kind_judge import kind_fidelity
from m2l_l2m.metrics.motion_stats import RATE_HZ, STAT_NAMES, compare_by_kind
from m2l_l2m.models.mdn import MixtureParams, component_log_densities
from m2l_l2m.models.steps import frame_joint_mask, frames_to_steps, steps_to_frames


def _kind_of(dm: MotionLanguageDataModule, motion_id: str) -> str:
    truth = dm.corpus.meta[dm.corpus.motion_ids.index(motion_id)].get("synthetic")
    if truth is None:
        raise UsageError(f"m2l analyze generation needs the synthetic corpus (motion {motion_id} has no true kind)")
    return str(truth["kind"])


@torch.no_grad()
def teacher_forced(model, words, word_lengths, motion, lengths, encoding=None) -> dict[str, torch.Tensor]:  # noqa: ANN001
    """Teacher-forced pass in frame terms.

    :param motion: [B, T, F] frames; :param encoding: a context [B, C] to use instead of the
        sentences' own.
    :return: ``log_likelihood`` [B] (exact mixture log density of the active joints, summed) and
        ``mode`` [B, T, J] (the most likely component's mean for each frame, given the recorded past).
    """
    cfg = model.cfg
    steps, step_lengths = frames_to_steps(motion, lengths, cfg.reduction)
    if encoding is None:
        encoding = model.encode(words, word_lengths)
    params: MixtureParams = model.decode(encoding, steps, step_lengths)
    n = steps.shape[1]
    mask = frame_joint_mask(lengths, n, cfg.reduction, cfg.joints)
    first = params.first_steps(n)
    log_density = component_log_densities(first, steps[..., :-1], mask)
    log_likelihood = torch.logsumexp(first.log_weights + log_density, dim=-1).sum(1)
    best = first.log_weights.argmax(-1)  # [B, n]
    mode = first.means.gather(2, best[..., None, None].expand(-1, -1, 1, first.means.shape[-1]))[:, :, 0]
    flag = steps.new_ones(mode.shape[:-1] + (1,))
    frames, _ = steps_to_frames(torch.cat([mode, flag], dim=-1), step_lengths, cfg.reduction)
    return {"log_likelihood": log_likelihood, "mode": frames[:, : motion.shape[1], :-1]}


# the words whose swap names the opposite side or direction: a mirror image's, and forward <-> backward
OPPOSITE_WORDS = {**MIRROR_WORDS, "forward": "backward", "backward": "forward",
                  "forwards": "backwards", "backwards": "forwards"}  # fmt: skip


def mirror_word_ids(words: torch.Tensor, vocabulary: Sequence[str]) -> tuple[torch.Tensor, torch.Tensor]:
    """Sentences with every side and direction word swapped for its mirror (``OPPOSITE_WORDS``).

    :param words: [B, L] word ids; :param vocabulary: the words by id.
    :return: the mirrored [B, L] ids, and [B] bool: the rows that had a word to swap. A word whose
        mirror is not in the vocabulary stays.
    """
    index = {w: i for i, w in enumerate(vocabulary)}
    mapping = torch.arange(len(vocabulary), device=words.device)
    for word, mirror in OPPOSITE_WORDS.items():
        if word in index and mirror in index:
            mapping[index[word]] = index[mirror]
    mirrored = mapping[words]
    return mirrored, (mirrored != words).any(dim=1)


def _rmse_by_second(pairs: Sequence[tuple[np.ndarray, np.ndarray]], seconds: int) -> list[float | None]:
    """Per second of time, the RMSE between predicted and recorded frames over the pairs alive then."""
    sums, counts = np.zeros(seconds), np.zeros(seconds)
    for predicted, recorded in pairs:
        n = min(len(predicted), len(recorded), seconds * int(RATE_HZ))
        if n == 0:
            continue
        err = ((predicted[:n] - recorded[:n]) ** 2).mean(1)
        idx = (np.arange(n) // RATE_HZ).astype(int)
        np.add.at(sums, idx, err)
        np.add.at(counts, idx, 1)
    return [float(np.sqrt(s / c)) if c else None for s, c in zip(sums, counts)]


def diagnose(
    module, dm: MotionLanguageDataModule, split: str = "test", max_sentences: int | None = 128,  # noqa: ANN001
    seconds: int = 10, progress: Callable[[int], None] | None = None,
) -> dict[str, Any]:  # fmt: skip
    """Run every diagnostic on up to ``max_sentences`` sentences of ``split`` (see the module doc).

    :return: a JSON-ready dict; ``_examples`` holds per kind one (recorded, generated) pair of [T, J]
        arrays for the pictures (dropped before writing JSON).
    """
    model = module.model.eval()
    device = next(model.parameters()).device
    own, swapped, frames_total = 0.0, 0.0, 0
    mirror: dict[str, dict[str, float]] = {}  # per kind: own and mirrored log likelihood, frames, sentences
    vocabulary = module.hparams.data_state["vocab"]
    tf_pairs, fr_pairs, generated, kinds, examples = [], [], [], [], {}
    seen = 0
    for batch in dm.eval_dataloader(split, "annotations", shard=False):
        if max_sentences is not None and seen >= max_sentences:
            break
        seen += len(batch)
        words, word_lengths = batch.words.to(device), batch.word_lengths.to(device)
        motion, lengths = batch.motion.to(device), batch.motion_lengths.to(device)
        batch_kinds = [_kind_of(dm, i) for i in batch.motion_ids]
        encoding = model.encode(words, word_lengths)
        tf = teacher_forced(model, words, word_lengths, motion, lengths, encoding)
        other = torch.as_tensor(_other_kind_rows(batch_kinds), dtype=torch.long, device=device)
        tf_other = teacher_forced(model, words, word_lengths, motion, lengths, encoding.index_select(0, other))
        own += float(tf["log_likelihood"].sum())
        swapped += float(tf_other["log_likelihood"].sum())
        frames_total += int(lengths.sum())
        _mirror_swap(model, mirror, words, word_lengths, motion, lengths, encoding, tf, batch_kinds, vocabulary)
        motions = ranked_joints(module.generate(words, word_lengths))
        for i, kind in enumerate(batch_kinds):
            n = int(lengths[i])
            recorded = motion[i, :n, :-1].cpu().numpy()
            ranked = motions[i]
            tf_pairs.append((tf["mode"][i, :n].cpu().numpy(), recorded))
            fr_pairs.append((ranked[0], recorded))
            generated.append(ranked)
            kinds.append(kind)
            examples.setdefault(kind, (recorded, ranked[0], batch.texts[i]))
        if progress is not None:
            progress(seen)
    if not kinds:
        raise UsageError(f"no sentences in split {split!r}")
    recorded, recorded_kinds = recorded_motions(dm, split)
    judge = train_kind_judge(dm)
    swap = {"log_likelihood_per_frame_own": own / frames_total,
            "log_likelihood_per_frame_swapped": swapped / frames_total,
            "gap": (own - swapped) / frames_total}  # fmt: skip
    errors = {"teacher_forced_rmse": _rmse_by_second(tf_pairs, seconds),
              "free_running_rmse": _rmse_by_second(fr_pairs, seconds)}  # fmt: skip
    return {"split": split, "sentences": len(kinds), "context_swap": swap, "mirror_swap": _mirror_summary(mirror),
            "error_by_second": errors, "per_kind": compare_by_kind([g[0] for g in generated], kinds, recorded,
                                                                   recorded_kinds),
            "kind_fidelity": kind_fidelity(judge, generated, kinds), "_examples": examples}  # fmt: skip


def _mirror_swap(model, sums_by_kind: dict[str, dict[str, float]], words: torch.Tensor, word_lengths: torch.Tensor,
                 motion: torch.Tensor, lengths: torch.Tensor, encoding: torch.Tensor, tf: dict[str, torch.Tensor],
                 kinds: list[str], vocabulary: list[str]) -> None:  # noqa: ANN001  # fmt: skip
    """Add to ``sums_by_kind`` the batch's sentences that name a side or direction: their recorded
    motion's log likelihood under their own and under the mirrored sentence, and how far the
    mirror moves the context (|c - c'| / |c|)."""
    mirrored, named = mirror_word_ids(words, vocabulary)
    if not bool(named.any()):
        return
    mirrored_encoding = model.encode(mirrored, word_lengths)
    tf_mirror = teacher_forced(model, mirrored, word_lengths, motion, lengths, mirrored_encoding)
    change = (encoding - mirrored_encoding).norm(dim=-1) / encoding.norm(dim=-1)
    for i in named.nonzero()[:, 0].tolist():
        sums = sums_by_kind.setdefault(kinds[i], dict.fromkeys(("own", "mirrored", "frames", "sentences",
                                                                "context_change"), 0.0))  # fmt: skip
        sums["own"] += float(tf["log_likelihood"][i])
        sums["mirrored"] += float(tf_mirror["log_likelihood"][i])
        sums["frames"] += int(lengths[i])
        sums["sentences"] += 1
        sums["context_change"] += float(change[i])


def _mirror_summary(per_kind: dict[str, dict[str, float]]) -> dict[str, Any]:
    """Per active frame, own and mirrored log likelihood and their gap: over all sentences that name
    a side or direction, and per kind (``per_kind``, sorted)."""

    def summary(sums: dict[str, float]) -> dict[str, Any]:
        frames = sums["frames"]
        own = sums["own"] / frames if frames else None
        mirrored = sums["mirrored"] / frames if frames else None
        gap = None if own is None else own - mirrored
        change = sums["context_change"] / sums["sentences"] if sums["sentences"] else None
        return {"sentences": int(sums["sentences"]), "log_likelihood_per_frame_own": own,
                "log_likelihood_per_frame_mirrored": mirrored, "gap": gap, "context_change": change}  # fmt: skip

    keys = ("own", "mirrored", "frames", "sentences", "context_change")
    total = {key: sum(s[key] for s in per_kind.values()) for key in keys}
    return {**summary(total), "per_kind": {kind: summary(per_kind[kind]) for kind in sorted(per_kind)}}


def _other_kind_rows(kinds: Sequence[str]) -> torch.Tensor:
    """For each row the index of another row, of a different kind where the batch has one."""
    n = len(kinds)
    out = []
    for i in range(n):
        candidates = [(i + d) % n for d in range(1, n)]
        different = [j for j in candidates if kinds[j] != kinds[i]]
        out.append((different or candidates or [i])[0])
    return torch.tensor(out)


def diagnosis_markdown(d: dict[str, Any], title: str = "") -> str:
    """The diagnostics as markdown tables."""
    cs, err, fid = d["context_swap"], d["error_by_second"], d["kind_fidelity"]
    out = [f"# Language to motion: generation diagnostics{f' ({title})' if title else ''}", "",
           f"Split {d['split']}, {d['sentences']} sentences.", "",
           "## Does the decoder use the sentence? (teacher-forced log likelihood per active frame)", "",
           "| own sentence | another kind's sentence | gap |", "|---:|---:|---:|",
           f"| {cs['log_likelihood_per_frame_own']:.3f} | {cs['log_likelihood_per_frame_swapped']:.3f} | "
           f"{cs['gap']:.3f} |", "",
           *_mirror_markdown(d.get("mirror_swap")),
           "## Error against the recorded motion over time (RMSE, z units)", "",
           "| second | teacher-forced (mode given the recorded past) | free-running (rank 1) |",
           "|---:|---:|---:|"]  # fmt: skip
    for s, (a, b) in enumerate(zip(err["teacher_forced_rmse"], err["free_running_rmse"])):
        if a is None and b is None:
            continue
        out.append(f"| {s}-{s + 1} | {_num(a)} | {_num(b)} |")
    out += ["", "## Independent kind judge", "",
            f"Rank 1: {100 * fid['rank1']:.1f} %, any of W: {100 * fid['any']:.1f} % "
            f"(predicted at rank 1: {', '.join(f'{k} {v}' for k, v in fid['predicted'].items())}).", "",
            "## Per kind: rank-1 generated / recorded (means over the kind's 8 most moving joints)", "",
            "| kind | n | " + " | ".join(f"{n} gen / rec" for n in STAT_NAMES) + " | judge rank 1 |",
            "|---|---:|" + "---:|" * (len(STAT_NAMES) + 1)]  # fmt: skip
    for kind, row in d["per_kind"].items():
        if kind == "all":
            continue
        cells = [f"{row['generated'][n]:.3g} / {row['recorded'][n]:.3g}" for n in STAT_NAMES]
        out.append(f"| {kind} | {row['n_generated']} | " + " | ".join(cells) +
                   f" | {100 * fid['per_kind'].get(kind, 0):.0f} % |")  # fmt: skip
    if "all" in d["per_kind"]:
        w = d["per_kind"]["all"]["kinds_within_25pct"]
        out += ["", f"Kinds within 25 % of recorded: duration {100 * w['duration']:.0f} %, "
                    f"mean |velocity| {100 * w['mean_abs_velocity']:.0f} %."]  # fmt: skip
    return "\n".join(out) + "\n"


def _mirror_markdown(m: dict[str, Any] | None) -> list[str]:
    if not m or not m["sentences"]:
        return ["No sentence names a side or a direction: no mirror swap.", ""]
    out = [f"## Does it use the side and direction words? ({m['sentences']} sentences that name one)", "",
           "| kind | sentences | own sentence | left <-> right, forward <-> backward | gap | context moved |",
           "|---|---:|---:|---:|---:|---:|"]  # fmt: skip
    for kind, row in [("all", m), *m.get("per_kind", {}).items()]:
        out.append(f"| {kind} | {row['sentences']} | {row['log_likelihood_per_frame_own']:.3f} | "
                   f"{row['log_likelihood_per_frame_mirrored']:.3f} | {row['gap']:.3f} | "
                   f"{row['context_change']:.3f} |")  # fmt: skip
    return [*out, "Context moved: the mean of |c - c'| / |c| for the sentence's context c and its mirror's c'.", ""]


def _num(v: float | None) -> str:
    return "" if v is None else f"{v:.3f}"


def plot_diagnosis(d: dict[str, Any], out: Path, joint_names: Sequence[str]) -> list[Path]:
    """Error over time, and per kind the moving joints of a recorded vs a generated motion."""
    plt = pyplot()
    paths = []
    fig, ax = plt.subplots(figsize=(6, 3.2))
    for key, label in (("teacher_forced_rmse", "teacher-forced"), ("free_running_rmse", "free-running (rank 1)")):
        values = [np.nan if v is None else v for v in d["error_by_second"][key]]
        ax.plot(np.arange(len(values)) + 0.5, values, marker="o", label=label)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("RMSE vs recorded [z]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    paths.append(save_figure(fig, out / "error_over_time.png", "Error against the recorded motion"))
    for kind, (recorded, generated, text) in sorted(d["_examples"].items()):
        joints = d["per_kind"].get(kind, {}).get("joints", list(range(3)))[:3]
        fig, axes = plt.subplots(len(joints), 1, figsize=(6, 1.7 * len(joints)), sharex=True, squeeze=False)
        for ax, j in zip(axes[:, 0], joints):
            ax.plot(np.arange(len(recorded)) / RATE_HZ, recorded[:, j], "k--", lw=1, label="recorded")
            ax.plot(np.arange(len(generated)) / RATE_HZ, generated[:, j], color="tab:blue", lw=1.3, label="generated")
            ax.set_ylabel(str(joint_names[j]).removesuffix("_joint"), fontsize=8)
            ax.grid(alpha=0.3)
        axes[0, 0].legend(fontsize=7, loc="upper right")
        axes[-1, 0].set_xlabel("time [s]")
        paths.append(save_figure(fig, out / f"trajectories_{kind}.png", f'{kind}: "{text}" (z units)'))
    return paths
