"""What a tokenizer's reconstruction of a gait loses: per gait kind (walk, jog, run), the judge's
verdict on the recordings and on their reconstructions, how much of each kind of judge feature the
reconstruction keeps, and which features, put back from the recording, let the judge name the
kind again.

    python -m m2l_l2m.research.gait_fidelity TOKENIZER_RUN|L2M_TOKENS_RUN [SPLIT ...]

The judge (:mod:`m2l_l2m.metrics.kind_judge`) reads four statistics of each feature column (mean,
std, mean |velocity|, range). The columns fall into body parts: legs (hips, knees, ankles, feet),
arms (shoulders, elbows, wrists), torso (pelvis, torso, neck, head) and the root block. For each
(statistic, part) the table gives ``kept``: the reconstruction's statistic over the recording's
(summed over the part's columns; for the mean, the mean absolute shift in z-units instead), and
``recovers``: of the reconstructions the judge names wrongly, the share it names right once that
group of features is taken from the recording (the rest stay the reconstruction's). A group that
recovers most misjudged gaits is what the codes lose. Last, the judge's most important features with
each gait's median, recorded and reconstructed: where a reconstruction moves one towards another
gait's. Each gait's amplitude (:func:`leg_amplitude`) is set recorded against reconstructed:
a codebook that writes a kind's typical amplitude instead of the motion's own correlates near 0.
The cycle's period (the autocorrelation's,
:func:`~m2l_l2m.models.phases.motion_period`) of reconstruction over recording is given per kind.
Synthetic corpus only (the kinds are the generator's).
"""

from __future__ import annotations

import json
from collections import defaultdict
from typing import Any

import numpy as np
import torch

GAITS = ("walk", "jog", "run")
STATISTICS = ("mean", "std", "velocity", "range")
"""The order of :func:`~m2l_l2m.metrics.kind_judge.kind_features`' blocks."""
PARTS = {"legs": "HKAF", "arms": "SEW"}
"""Body parts by the second letter of an MMM joint name (``LKx``: the left knee); the rest is torso."""


def column_parts(joints: tuple[str, ...], root_columns: int) -> list[str]:
    """The body part of each feature column: ``legs``, ``arms`` or ``torso`` by the joint's name
    (``LKx``, ``REy``; a name starting with B, or any other, is torso), then ``root`` for each of the
    root block's ``root_columns``."""
    parts = []
    for name in joints:
        side_limb = len(name) > 1 and name[0] in "LR"
        part = next((p for p, letters in PARTS.items() if side_limb and name[1] in letters), "torso")
        parts.append(part)
    return parts + ["root"] * root_columns


def feature_groups(parts: list[str]) -> dict[tuple[str, str], np.ndarray]:
    """``{(statistic, part): indices into kind_features' vector}`` for the columns' ``parts``
    (F columns: the vector is [4F], one block of F per statistic), with ``(statistic, "all")`` for
    every column's statistic and ``("all", part)`` for every statistic of a part's columns."""
    width = len(parts)
    groups = {}
    for s, statistic in enumerate(STATISTICS):
        for part in dict.fromkeys(parts):
            groups[(statistic, part)] = np.array([s * width + c for c, p in enumerate(parts) if p == part])
    for s, statistic in enumerate(STATISTICS):
        groups[(statistic, "all")] = np.arange(s * width, (s + 1) * width)
    for part in dict.fromkeys(parts):
        groups[("all", part)] = np.concatenate([groups[(statistic, part)] for statistic in STATISTICS])
    return groups


def kept_share(recorded: np.ndarray, rebuilt: np.ndarray, statistic: str) -> float:
    """How much of one group's statistic a reconstruction keeps: ``rebuilt.sum() / recorded.sum()``
    over the group's features [N, G] of N motions (std, velocity, range), or the mean absolute
    difference for ``mean`` and ``all`` (z-units)."""
    if statistic in ("mean", "all"):
        return float(np.abs(rebuilt - recorded).mean())
    return float(rebuilt.sum() / max(float(recorded.sum()), 1e-12))


def leg_amplitude(frames: np.ndarray, legs: np.ndarray) -> float:
    """A gait's amplitude: the mean over the leg columns ``legs`` of their std over the middle third
    of the motion's frames [T, F] (clear of the rests at its start and end)."""
    t = frames.shape[0]
    middle = frames[t // 3 : max(2 * t // 3, t // 3 + 1)]
    return float(middle[:, legs].std(0).mean())


def amplitude_kept(amplitudes: np.ndarray) -> dict[str, float | None]:
    """``amplitudes`` [N, 2] (recorded, rebuilt) of N motions -> ``{"r": their correlation, "slope":
    of rebuilt on recorded (least squares), "rmse"}``; r and slope None for fewer than 3 motions or
    recordings that do not vary. A codebook that writes each kind's typical amplitude has r near 0."""
    x, y = amplitudes[:, 0], amplitudes[:, 1]
    rmse = round(float(np.sqrt(((y - x) ** 2).mean())), 3) if len(x) else None
    if len(x) < 3 or x.std() < 1e-9:
        return {"r": None, "slope": None, "rmse": rmse}
    r = float(np.corrcoef(x, y)[0, 1]) if y.std() > 1e-9 else 0.0
    return {"r": round(r, 3), "slope": round(float(np.polyfit(x, y, 1)[0]), 3), "rmse": rmse}


def swap_recovery(
    predict: Any, recorded: np.ndarray, rebuilt: np.ndarray, kinds: list[str],
    groups: dict[tuple[str, str], np.ndarray],
) -> dict[tuple[str, str], float | None]:  # fmt: skip
    """Of the reconstructions ``predict`` (features [N, D] -> N kinds) names wrongly, the share it
    names right when one group's features come from the recording: ``{group: share}`` (None where
    none is wrong). ``recorded`` and ``rebuilt`` [N, D] row by row the same motions, of ``kinds``."""
    wrong = np.array([p != k for p, k in zip(predict(rebuilt), kinds)], dtype=bool)
    if not wrong.any():
        return dict.fromkeys(groups)
    truth = [k for k, w in zip(kinds, wrong) if w]
    out = {}
    for name, index in groups.items():
        mixed = rebuilt[wrong].copy()
        mixed[:, index] = recorded[wrong][:, index]
        out[name] = round(float(np.mean([p == k for p, k in zip(predict(mixed), truth)])), 3)
    return out


def gait_rows(
    predict: Any, recorded: np.ndarray, rebuilt: np.ndarray, kinds: list[str],
    groups: dict[tuple[str, str], np.ndarray], periods: np.ndarray, chance: Any = None,
    amplitudes: np.ndarray | None = None,
) -> list[dict[str, Any]]:  # fmt: skip
    """One row per gait kind present: ``{"kind", "n", "recorded_right", "rebuilt_right",
    "rebuilt_instead": {kind: count}, "period_kept": median of rebuilt / recorded period over the
    motions with both (None without), "groups": {"statistic/part": {"kept", "recovers"}}}``;
    ``periods`` [N, 2] (recorded, rebuilt) in frames, 0 where no cycle. With ``chance`` (features
    [N, D] and a kind -> the judge's probability of that kind [N]) also ``recorded_chance`` and
    ``rebuilt_chance``, the medians: how far from the judge's border the motions lie. With
    ``amplitudes`` [N, 2] (:func:`leg_amplitude`, recorded and rebuilt) also ``amplitude``:
    :func:`amplitude_kept` over the kind's motions."""
    rows = []
    for kind in GAITS:
        mask = np.array([k == kind for k in kinds])
        if not mask.any():
            continue
        truth = [kind] * int(mask.sum())
        named = predict(rebuilt[mask])
        instead: dict[str, int] = defaultdict(int)
        for n in named:
            if n != kind:
                instead[n] += 1
        both = periods[mask][(periods[mask] > 0).all(1)]
        recovery = swap_recovery(predict, recorded[mask], rebuilt[mask], truth, groups)
        rows.append({
            "kind": kind, "n": int(mask.sum()),
            "recorded_right": round(float(np.mean([p == kind for p in predict(recorded[mask])])), 3),
            "rebuilt_right": round(float(np.mean([p == kind for p in named])), 3),
            "rebuilt_instead": dict(instead),
            "period_kept": round(float(np.median(both[:, 1] / both[:, 0])), 3) if len(both) else None,
            **({} if chance is None else {
                "recorded_chance": round(float(np.median(chance(recorded[mask], kind))), 3),
                "rebuilt_chance": round(float(np.median(chance(rebuilt[mask], kind))), 3)}),
            **({} if amplitudes is None else {"amplitude": amplitude_kept(amplitudes[mask])}),
            "groups": {f"{s}/{p}": {"kept": round(kept_share(recorded[mask][:, i], rebuilt[mask][:, i], s), 3),
                                    "recovers": recovery[(s, p)]} for (s, p), i in groups.items()},
        })  # fmt: skip
    return rows


def judged_features(
    importances: np.ndarray, names: list[str], recorded: np.ndarray, rebuilt: np.ndarray, kinds: list[str],
    top: int = 10,
) -> list[dict[str, Any]]:  # fmt: skip
    """The judge's ``top`` most important features (``importances`` [D], D = 4F; ``names`` the F
    columns'), each ``{"feature": "statistic/column", "importance", "recorded": {gait: median},
    "rebuilt": {gait: median}}`` over the motions of each gait present (features [N, D])."""
    width = len(names)
    rows = []
    for index in np.argsort(-importances, kind="stable")[:top]:
        name = f"{STATISTICS[index // width]}/{names[index % width]}"
        row: dict[str, Any] = {"feature": name, "importance": round(float(importances[index]), 4),
                               "recorded": {}, "rebuilt": {}}  # fmt: skip
        for kind in GAITS:
            mask = np.array([k == kind for k in kinds])
            if mask.any():
                row["recorded"][kind] = round(float(np.median(recorded[mask, index])), 3)
                row["rebuilt"][kind] = round(float(np.median(rebuilt[mask, index])), 3)
        rows.append(row)
    return rows


def gait_fidelity(run: str, splits: tuple[str, ...] = ("val", "test"), top: int = 10) -> dict[str, Any]:
    """``{"splits", "rows": gait_rows(...), "features": judged_features(...)}`` for the recorded gaits
    of one action in ``splits`` of a tokenizer's (or a token model's tokenizer's) corpus, judged by
    the judge of ``m2l-eval``."""
    from m2l_l2m.evaluation.kind_judging import train_kind_judge
    from m2l_l2m.metrics.kind_judge import kind_features
    from m2l_l2m.models.phases import motion_period
    from m2l_l2m.research.runs import load_run, run_tokenizer

    module, dm = load_run(run)
    tokenizer = run_tokenizer(module)
    judge = train_kind_judge(dm)
    kind_of = {m: meta["synthetic"]["kind"] for m, meta in zip(dm.corpus.motion_ids, dm.corpus.meta)}
    layout = module.layout
    parts = column_parts(layout.joints, len(layout.root))
    legs = np.array([c for c, p in enumerate(parts) if p == "legs"])
    recorded, rebuilt, kinds, periods, amplitudes = [], [], [], [], []
    with torch.no_grad():
        for split in splits:
            for batch in dm.eval_dataloader(split, "motions", shard=False):
                frames, lengths = batch.motion[..., :-1], batch.motion_lengths
                tokens = tokenizer.encode(frames, lengths)
                again, again_lengths = tokenizer.decode(tokens), tokens.counts * tokenizer.cfg.stride
                keep = [i for i, m in enumerate(batch.motion_ids) if kind_of[m] in GAITS]
                period = torch.stack([motion_period(frames, lengths), motion_period(again, again_lengths)], -1)
                for i in keep:
                    pair = frames[i, : int(lengths[i])].numpy(), again[i, : int(again_lengths[i])].numpy()
                    recorded.append(kind_features(pair[0]))
                    rebuilt.append(kind_features(pair[1]))
                    kinds.append(kind_of[batch.motion_ids[i]])
                    periods.append(period[i].numpy())
                    amplitudes.append([leg_amplitude(pair[0], legs), leg_amplitude(pair[1][: len(pair[0])], legs)])
    groups, forest = feature_groups(parts), judge.forest
    recorded_x, rebuilt_x = np.stack(recorded), np.stack(rebuilt)

    def chance(x: np.ndarray, kind: str) -> np.ndarray:
        return forest.predict_proba(x)[:, list(forest.classes_).index(kind)]

    rows = gait_rows(lambda x: [str(k) for k in forest.predict(x)], recorded_x, rebuilt_x, kinds, groups,
                     np.stack(periods), chance, np.array(amplitudes))  # fmt: skip
    features = judged_features(forest.feature_importances_, list(layout.names), recorded_x, rebuilt_x, kinds, top)
    return {"splits": list(splits), "rows": rows, "features": features}


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    usage = "python -m m2l_l2m.research.gait_fidelity TOKENIZER_RUN|L2M_TOKENS_RUN [SPLIT ...]"
    args = parse_arguments(argv, usage, (1, 4))
    if args is None:
        return 2
    run, *splits = args.positional
    result = gait_fidelity(run, tuple(splits) or ("val", "test"))
    print(f"{'+'.join(result['splits'])}: recorded gaits and their reconstructions")
    for row in result["rows"]:
        print(f"\n{row['kind']} (n={row['n']}): recorded judged right {row['recorded_right']}, reconstructed "
              f"{row['rebuilt_right']} (instead {row['rebuilt_instead']}), period kept {row['period_kept']}, "
              f"the judge's median chance of {row['kind']}: recorded {row.get('recorded_chance')}, "
              f"reconstructed {row.get('rebuilt_chance')}; the legs' amplitude {row.get('amplitude')}")  # fmt: skip
        print("| features | kept | recovers |\n|---|---:|---:|")
        for name, group in row["groups"].items():
            print(f"| {name} | {group['kept']} | {group['recovers']} |")
    present = [kind for kind in GAITS if any(r["kind"] == kind for r in result["rows"])]
    print("\nthe judge's most important features, median over each gait's motions\n| feature | importance | "
          + " | ".join(f"recorded {k}" for k in present) + " | " + " | ".join(f"reconstructed {k}" for k in present)
          + " |\n|---|" + "---:|" * (1 + 2 * len(present)))  # fmt: skip
    for f in result["features"]:
        values = [f["recorded"][k] for k in present] + [f["rebuilt"][k] for k in present]
        print(f"| {f['feature']} | {f['importance']} | " + " | ".join(str(v) for v in values) + " |")
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
