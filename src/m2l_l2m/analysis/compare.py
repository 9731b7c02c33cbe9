"""Language-to-motion models side by side: one table from the ``results.json`` of their m2l-eval runs."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from m2l_l2m.errors import UsageError

ROWS: tuple[tuple[str, str], ...] = (
    ("round trip BLEU-4, rank 1", "bleu"),
    ("relative to the describer on recorded motions", "relative"),
    ("round trip names the kind", "kind"),
    ("... the side (where named)", "side"),
    ("... the direction (where named)", "direction"),
    ("... the direction, where the sentence names it", "sentence_direction"),
    ("independent judge, rank 1", "judge"),
    ("independent judge, joint angles only", "judge_joints"),
    ("all W ranks judged the right kind", "judge_all"),
    ("all W ranks keep the kind (round trip)", "kind_all_ranks"),
    ("kinds with mean abs velocity within 25 %", "velocity"),
    ("kinds with duration within 25 %", "duration"),
    ("repeats as often as the sentence says", "count"),
    ("spread of the W ranks (1: as two recordings of a kind)", "spread"),
    ("protocol R@1 / R@3 (recorded motions)", "r_precision"),
    ("protocol FID (recorded motions vs training)", "fid"),
    ("protocol MultiModality", "multimodality"),
)


def load_results(folder: str | Path) -> dict[str, Any]:
    """The ``results.json`` of an m2l-eval folder of a language-to-motion checkpoint.

    :raises FileNotFoundError: when the folder has none; :raises ValueError: for another task's.
    """
    path = Path(folder) / "results.json"
    if not path.is_file():
        raise FileNotFoundError(f"{folder} has no results.json: run m2l-eval on a language-to-motion checkpoint first")
    results = json.loads(path.read_text())
    if results.get("task") != "l2m":
        raise UsageError(f"{path} is the evaluation of a {results.get('task')!r} checkpoint, not of language to motion")
    return results


def summary_row(results: dict[str, Any], split: str) -> dict[str, str]:
    """The cells of one model's column for ``split`` (text, "-" where not measured)."""
    pct = lambda v: "-" if v is None else f"{100 * v:.1f} %"  # noqa: E731
    semantic = results.get("semantic_accuracy", {}).get(split, {})
    judge = results.get("kind_fidelity", {}).get(split, {})
    joints = results.get("kind_fidelity_joints", {}).get(split)
    table = results.get("generated_vs_recorded", {}).get(split, {})
    kinds = [k for k in table if k != "all"]

    def within(stat: str) -> str:
        if not kinds:
            return "-"
        return f"{sum(abs(table[k]['ratio'][stat] - 1) <= 0.25 for k in kinds)} of {len(kinds)}"

    named = lambda key: "-" if semantic.get(key) is None else f"{pct(semantic[key])} ({semantic[f'{key}_named']})"  # noqa: E731
    count = results.get("count_fidelity", {}).get(split)
    spread = results.get("rank_spread", {}).get(split)
    return {
        "bleu": f"{results['roundtrip_bleu'][split][0]:.4f}",
        "relative": pct(results["relative"][split][0]),
        "kind": pct(semantic.get("kind")),
        "side": named("side"),
        "direction": named("direction"),
        "sentence_direction": named("sentence_direction"),
        "judge": pct(judge.get("rank1")),
        "judge_joints": pct(joints["rank1"]) if joints else pct(judge.get("rank1")),
        "judge_all": pct(judge.get("all")),
        "kind_all_ranks": pct(semantic.get("kind_all_ranks")),
        "velocity": within("mean_abs_velocity"),
        "duration": within("duration"),
        "count": f"{pct(count['generated'])} of {count['n']}" if count else "-",
        "spread": f"{spread['ratio']:.2f}" if spread else "-",
        **protocol_cells(results, split),
    }


def protocol_cells(results: dict[str, Any], split: str) -> dict[str, str]:
    """The protocol's cells (m2l-eval with ``protocol.evaluator``), "-" where it was not run on ``split``."""
    protocol = results.get("protocol") or {}
    if protocol.get("split") != split or not protocol.get("models"):
        return {"r_precision": "-", "fid": "-", "multimodality": "-"}
    model, real = next(iter(protocol["models"].values())), protocol["real"]
    mm = model.get("multimodality")
    return {
        "r_precision": f"{model['top1']['mean']:.3f} / {model['top3']['mean']:.3f} "
        f"({real['top1']['mean']:.3f} / {real['top3']['mean']:.3f})",
        "fid": f"{model['fid']['mean']:.3f} ({real['fid']['mean']:.3f})",
        "multimodality": f"{mm['mean']:.3f}" if mm else "-",
    }


def comparison_markdown(named: Sequence[tuple[str, dict[str, Any]]], split: str = "test") -> str:
    """One markdown table, a column per (name, results) pair, a row per measure of :data:`ROWS`."""
    columns = [summary_row(results, split) for _, results in named]
    out = [f"| {split} | " + " | ".join(name for name, _ in named) + " |", "|---|" + "---:|" * len(named)]
    out += [f"| {label} | " + " | ".join(c[key] for c in columns) + " |" for label, key in ROWS]
    return "\n".join(out) + "\n"
