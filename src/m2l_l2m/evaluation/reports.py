"""The evaluations' markdown tables (``results.md``, ``protocol.md``), from their results' dicts."""

from __future__ import annotations

from typing import Any

from m2l_l2m.metrics.protocol import DIVERSITY_PAIRS, MULTIMODALITY_PAIRS

RANK_NAMES = ("1st", "2nd", "3rd", "4th", "5th", "6th", "7th", "8th", "9th", "10th")


COLUMNS = (("top1", "R@1 ↑"), ("top2", "R@2 ↑"), ("top3", "R@3 ↑"), ("fid", "FID ↓"), ("mm_dist", "MM-Dist ↓"),
           ("diversity", "Diversity →"), ("multimodality", "MModality ↑"))  # fmt: skip


def uncertainty_markdown(uncertainty: dict[str, dict[str, Any]]) -> list[str]:
    """The bootstrap intervals and the reference agreement, one row per split."""
    rows = {split: u for split, u in uncertainty.items() if u}
    if not rows:
        return []
    first = next(iter(rows.values()))
    level, resamples = 100 * first["level"], first["resamples"]
    out = [
        f"## How sure: rank 1 ({level:g} % percentile bootstrap over the split's motions, {resamples} resamples)",
        "",
        "| split | BLEU-4 rank 1 | interval | x nearest neighbour | interval | references' agreement | "
        "rank 1 on the same references | rows |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for split, u in rows.items():
        b, r, a = u["bleu_rank1"], u["vs_nearest_neighbour"], u["reference_agreement"]
        ratio = f"{r['value']:.2f}x | {r['low']:.2f}-{r['high']:.2f}x" if r else "n/a | n/a"
        out.append(
            f"| {split.capitalize()} | {b['value']:.4f} | {b['low']:.4f}-{b['high']:.4f} | {ratio} | "
            f"{a['references']:.4f} | {a['hypotheses']:.4f} | {a['rows']} |"
        )
    out += [
        "",
        "References' agreement: each reference of a motion with two or more, scored (corpus BLEU-4) against that "
        "motion's other references: how well the annotators describe like each other. The next column scores "
        "the rank-1 description against exactly the same reference sets.",
        "",
    ]
    return out


def rank_table(table: dict[str, list[float]], width: int, percent: bool = False) -> list[str]:
    """Markdown rows of a per-rank table: one row per split, columns 1st..Wth."""
    fmt = (lambda v: f"{100 * v:.1f}%") if percent else (lambda v: f"{v:.4f}")  # noqa: E731
    header = ["| split | " + " | ".join(RANK_NAMES[:width]) + " |", "|---|" + "---:|" * width]
    return header + [f"| {s.capitalize()} | " + " | ".join(fmt(v) for v in vals) + " |" for s, vals in table.items()]


def captions_markdown(model: dict[str, dict[str, float]], neighbour: dict[str, dict[str, float]]) -> list[str]:
    """The caption metrics in the layout of TM2T's table (x 100, as the papers print them)."""
    if not model:
        return []
    out = ["## Caption metrics of the rank-1 description (x 100, the TM2T table's layout)", "",
           "| split | model | BLEU@1 | BLEU@4 | ROUGE-L | CIDEr |", "|---|---|---:|---:|---:|---:|"]  # fmt: skip
    for split, row in model.items():
        for name, values in (("this model", row), ("nearest neighbour", neighbour.get(split))):
            if values:
                cells = " | ".join(f"{100 * values[k]:.1f}" for k in ("bleu1", "bleu4", "rouge_l", "cider"))
                out.append(f"| {split.capitalize()} | {name} | {cells} |")
    out += ["", "BLEU@1 and BLEU@4: corpus BLEU (torchmetrics); ROUGE-L: F-measure against the best reference "
            "(torchmetrics); CIDEr: CIDEr-D as coco-caption computes it (`m2l_l2m.metrics.captions`), document "
            "frequencies over the split's references.", ""]  # fmt: skip
    return out


def results_markdown(results: dict[str, Any], width: int) -> str:
    """The paper's table 2 layout (rows Train/Test, columns 1st..5th), then baselines and semantics."""
    out = ["# Motion to language: corpus BLEU-4 per hypothesis rank", "", *rank_table(results["bleu"], width), ""]
    out += ["## Baselines (BLEU-4)", "", "| split | most frequent sentence | nearest neighbour |", "|---|---:|---:|"]
    for split, b in results["baselines"].items():
        if isinstance(b, dict):
            out.append(f"| {split.capitalize()} | {b['most_frequent_sentence']:.4f} | {b['nearest_neighbour']:.4f} |")
    out += ["", f'Most frequent training sentence: "{results["baselines"].get("most_frequent_sentence_text", "")}".']
    out += ["Nearest neighbour: the first annotation of the training motion with the closest per-joint mean and "
            "standard deviation (leave-one-out on the training split).", ""]  # fmt: skip
    out += uncertainty_markdown(results.get("uncertainty") or {})
    out += captions_markdown(results.get("captions") or {}, results.get("captions_nearest_neighbour") or {})
    if results.get("semantic_accuracy"):
        out += semantic_table(
            results["semantic_accuracy"],
            "Semantic accuracy of the rank-1 description (synthetic corpus)",
            "kind: share of all motions; others: share right where the description names it (count named).",
        )
    out += steps_markdown(results.get("step_accuracy") or {})
    for split, tables in (results.get("confusion") or {}).items():
        if split != "train":
            out += confusion_markdown(tables, split)
    return "\n".join(out)


def steps_markdown(steps: dict[str, dict[str, dict[str, Any]]]) -> list[str]:
    """The motions of several steps: how often the rank-1 description names their steps in order,
    for orders seen in training and held out of it (the semantic table above is single-step only)."""
    if not steps:
        return []
    out = ["## Motions of several steps: the steps named in order (rank 1)", "",
           "| split | seen orders | in order | every kind | held-out orders | in order | every kind |",
           "|---|---:|---:|---:|---:|---:|---:|"]  # fmt: skip
    for split, groups in steps.items():
        seen, held = groups["seen"], groups["held_out"]
        cells = [f"{g['n']} | {_pct(g['in_order'])} | {_pct(g['both_kinds'])}" for g in (seen, held)]
        out.append(f"| {split} | " + " | ".join(cells) + " |")
    return [*out, "", "The semantic accuracy above counts the motions of one action only.", ""]


def confusion_markdown(tables: dict[str, dict[str, dict[str, int]]], split: str) -> list[str]:
    """Markdown lines: per attribute, rows the true value, columns what the rank-1 description names
    (``(none)``: names no value), the diagonal in bold, and each row's share named correctly."""
    out = [f"## What the rank-1 descriptions name ({split}), against the truth", ""]
    for key, table in tables.items():
        if not table:
            continue
        columns = sorted({c for row in table.values() for c in row} - {"(none)"}) + ["(none)"]
        header = "| true \\ named | " + " | ".join(columns) + " | correct |"
        out += [f"**{key}** (rows: true; columns: named)", "", header, "|---|" + "---:|" * (len(columns) + 1)]
        for truth, row in table.items():
            cells = [f"**{row.get(c, 0)}**" if c == truth else str(row.get(c, 0) or "") for c in columns]
            right = row.get(truth, 0) / max(1, sum(row.values()))
            out.append(f"| {truth} | " + " | ".join(cells) + f" | {100 * right:.0f}% |")
        out.append("")
    return out


def semantic_table(accuracy: dict[str, dict[str, Any]], title: str, note: str) -> list[str]:
    """Markdown lines: per split the kind accuracy, and per named attribute its accuracy (count named)."""
    out = [f"## {title}", "", "| split | kind | side | direction | speed | count |", "|---|---:|---:|---:|---:|---:|"]
    for split, s in accuracy.items():
        named = [f"{_pct(s[k])} ({s[k + '_named']})" for k in ("side", "direction", "speed", "count")]
        out.append(f"| {split.capitalize()} | " + " | ".join([_pct(s["kind"]), *named]) + " |")
    return [*out, "", note, ""]


def _pct(value: float | None) -> str:
    return "n/a" if value is None else f"{100 * value:.1f}%"


def fidelity_markdown(results: dict[str, Any]) -> list[str]:
    """The independent kind judge, and generated vs recorded duration and speed per kind."""
    if not results.get("kind_fidelity"):
        return []
    out = ["## Kind fidelity (independent judge: a random forest on recorded training motions)", "",
           "| split | rank 1 | any of W | all W | sentences | most often predicted (rank 1) |",
           "|---|---:|---:|---:|---:|---|"]  # fmt: skip
    for key, label in (("kind_fidelity", ""), ("kind_fidelity_joints", ", joint angles only")):
        for split, f in results.get(key, {}).items():
            common = ", ".join(f"{k} {v}" for k, v in list(f["predicted"].items())[:3])
            out.append(f"| {split.capitalize()}{label} | {_pct(f['rank1'])} | {_pct(f['any'])} | "
                       f"{_pct(f.get('all'))} | {f['n']} | {common} |")  # fmt: skip
    out.append("")
    for split, spread in results.get("rank_spread", {}).items():
        out.append(
            f"How much the W ranks of a sentence differ ({split}, the judge's features): "
            f"{spread['ranks']:.2f} against {spread['recorded']:.2f} between two recordings of one kind "
            f"(ratio {spread['ratio']:.2f})."
        )
    for split, c in results.get("count_fidelity", {}).items():
        out.append(
            f"Repetitions ({split}): the rank-1 motion repeats as often as its sentence says for "
            f"{_pct(c['generated'])} of {c['n']} sentences that name a count (the cycle counter reads "
            f"{_pct(c['recorded'])} of {c['n_recorded']} recorded motions right)."
        )
    out.append("")
    for split, table in results.get("generated_vs_recorded", {}).items():
        out += [f"### Rank-1 generated vs recorded motions per kind ({split}; ratio generated / recorded)", "",
                "| kind | n | duration | temporal std | mean abs velocity | dominant frequency |",
                "|---|---:|---:|---:|---:|---:|"]  # fmt: skip
        for kind, row in table.items():
            if kind == "all":
                continue
            r = row["ratio"]
            out.append(f"| {kind} | {row['n_generated']} | {r['duration']:.2f} | {r['temporal_std']:.2f} | "
                       f"{r['mean_abs_velocity']:.2f} | {r['dominant_frequency']:.2f} |")  # fmt: skip
        if "all" in table:
            w = table["all"]["kinds_within_25pct"]
            out += ["", f"Kinds within 25 % of the recorded motions: duration {_pct(w['duration'])}, "
                        f"mean abs velocity {_pct(w['mean_abs_velocity'])}."]  # fmt: skip
        out.append("")
    return out


def roundtrip_markdown(results: dict[str, Any], width: int) -> str:
    """Tables 3 (round-trip BLEU per rank) and 4 (relative to the best motion-to-language BLEU)."""
    m2l = "; ".join(f"{s}: " + ", ".join(f"{v:.4f}" for v in vals) for s, vals in results["m2l_bleu"].items())
    out = ["# Language to motion: round-trip corpus BLEU-4 per motion rank (table 3)", "",
           *rank_table(results["roundtrip_bleu"], width), "",
           "## Relative to the best motion-to-language BLEU (table 4)", "",
           *rank_table(results["relative"], width, percent=True), "",
           f"Motion to language on the real motions, per rank: {m2l}", ""]  # fmt: skip
    if results.get("semantic_accuracy"):
        out += semantic_table(
            results["semantic_accuracy"],
            "Semantic accuracy of the round trip (synthetic corpus)",
            "Does the description of the rank-1 generated motion name what the input sentence names "
            "(parameters the sentence leaves out: the motion's true ones)?",
        )
        for split, s in results["semantic_accuracy"].items():
            if s.get("kind_by_rank"):
                ranks = ", ".join(_pct(v) for v in s["kind_by_rank"])
                width = len(s["kind_by_rank"])
                out += [f"Kind per motion rank ({split}, the describer on each rank's motion): {ranks}; all "
                        f"{width} keep the kind for {_pct(s['kind_all_ranks'])} of the sentences.", ""]  # fmt: skip
    out += step_generation_markdown(results.get("step_generation") or {})
    out += fidelity_markdown(results)
    return "\n".join(out)


def step_generation_markdown(figures: dict[str, dict[str, Any]]) -> list[str]:
    """The sentences of several steps: how often the step reader finds their steps in order in the
    rank-1 generated motion (and in the recording), seen and held-out orders; the boundaries' jerk."""
    if not figures:
        return []
    out = ["## Sentences of several steps: the steps in order in the rank-1 motion (the step reader)", "",
           "| split | seen orders | generated | recorded | held-out orders | generated | recorded |"
           " jerk at boundaries: peak, area (recorded) |",
           "|---|---:|---:|---:|---:|---:|---:|---:|"]  # fmt: skip
    for split, f in figures.items():
        cells = [f"{g['n']} | {_pct(g['generated'])} | {_pct(g['recorded'])}" for g in (f["seen"], f["held_out"])]
        gen, rec = f["transitions"]["generated"], f["transitions"]["recorded"]
        jerk = f"{_num(gen['peak'])}, {_num(gen['area'])} ({_num(rec['peak'])}, {_num(rec['area'])})"
        out.append(f"| {split} | " + " | ".join(cells) + f" | {jerk} |")
    return [*out, "", "Recorded: the same sentences' recordings read the same way (the ceiling).", ""]


def _num(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.0f}"


def protocol_markdown(protocol: dict[str, Any]) -> list[str]:
    """The protocol's table in the papers' layout: a Real row, then each model's."""
    header = "| | " + " | ".join(label for _, label in COLUMNS) + " |"
    title = (f"## The text-to-motion protocol ({protocol['split']} split, {protocol['sentences']} sentences, "
             f"{protocol['times']} repeats, mean ± 95 % interval)")  # fmt: skip
    out = [title, "", header, "|---|" + "---:|" * len(COLUMNS)]
    for label, row in (("Real", protocol["real"]), *protocol["models"].items()):
        cells = [_cell(row.get(key)) for key, _ in COLUMNS]
        out.append(f"| {label} | " + " | ".join(cells) + " |")
    if protocol.get("published"):
        judge = (f"Evaluator: `{protocol['evaluator']}`, Guo et al.'s published evaluator (Euclidean distances "
                 "between its embeddings, as in the papers).")  # fmt: skip
    else:
        judge = (f"Evaluator: `{protocol['evaluator']}` (trained here on this corpus: not the published KIT-ML "
                 "evaluator, so the numbers are not the papers'). Distances between unit-length embeddings "
                 "(0 to 2).")  # fmt: skip
    out += ["", f"{judge} Real: the recorded motions of the same sentences, FID against the recorded training "
            f"motions. Diversity over {DIVERSITY_PAIRS} pairs; MultiModality over {MULTIMODALITY_PAIRS} pairs "
            "of one sentence's generations.", ""]  # fmt: skip
    out += [f"**Units warning:** {line}." for line in protocol.get("units_warnings", [])]
    return out + ([""] if protocol.get("units_warnings") else [])


def _cell(value: dict[str, float] | None) -> str:
    if not value:
        return "-"
    return f"{value['mean']:.3f}" + (f" ± {value['interval']:.3f}" if value["interval"] else "")


def evaluator_markdown(results: dict[str, Any]) -> str:
    header = "| split | pairs | " + " | ".join(label for _, label in COLUMNS[:-1]) + " |"
    out = ["# The text-motion evaluator: the protocol on recorded motions", "", header,
           "|---|---|" + "---:|" * (len(COLUMNS) - 1)]  # fmt: skip
    for split, row in results["real"].items():
        for label, values in (("recorded", row), ("mismatched", results["mismatched"][split])):
            cells = [_cell(values.get(key)) for key, _ in COLUMNS[:-1]]
            out.append(f"| {split.capitalize()} ({row['sentences']}) | {label} | " + " | ".join(cells) + " |")
    out += ["", "Recorded: each sentence with its own motion; mismatched: with the motion of another sentence "
            "(a random permutation). FID against the recorded training motions.", ""]  # fmt: skip
    return "\n".join(out)


def _kind_columns(title: str, by_split: dict[str, Any], per_kind: str, leads: dict[str, Any]) -> list[str]:
    """Markdown lines of a table with a row per split: the ``leads`` columns ({header: cell of the
    split's entry}), then a column per kind of the entries' ``per_kind`` mappings (2 decimals)."""
    kinds = sorted({k for v in by_split.values() for k in v[per_kind]})
    out = ["", f"## {title}", "", "| split | " + " | ".join([*leads, *kinds]) + " |",
           "|---|" + "---:|" * (len(leads) + len(kinds))]  # fmt: skip
    for s, v in by_split.items():
        cells = [cell(v) for cell in leads.values()]
        cells += ["-" if k not in v[per_kind] else f"{v[per_kind][k]:.2f}" for k in kinds]
        out.append(f"| {s.capitalize()} | " + " | ".join(cells) + " |")
    return out


def tokenizer_markdown(results: dict[str, Any]) -> str:
    """The reconstruction table (one row per split), codebook use, and the describer's BLEU."""
    splits = list(results["reconstruction"])
    groups = sorted({g for s in splits for g in results["reconstruction"][s]["rmse_degrees"]})
    out = ["# Motion tokenizer: reconstruction", ""]
    if results.get("corpus"):
        out += [f"Corpus: {results['corpus']}.", ""]
    head = "| split | RMSE (z) | " + " | ".join(f"RMSE {g} (deg)" for g in groups)
    out += [head + " | points (mm) | root path (mm) | root at the end (mm) |", "|---|" + "---:|" * (len(groups) + 4)]
    fmt = lambda v: "-" if v is None else f"{v:.1f}"  # noqa: E731
    for s in splits:
        r = results["reconstruction"][s]
        degrees = " | ".join(f"{r['rmse_degrees'][g]:.2f}" for g in groups)
        out.append(f"| {s.capitalize()} | {r['rmse_z']:.3f} | {degrees} | {r['position_error_mm']:.1f} | "
                   f"{fmt(r['root_path_error_mm'])} | {fmt(r['root_end_error_mm'])} |")  # fmt: skip
    out += ["", "Points: the mean distance of the stick figure's points, the pose alone (root at the origin); "
            "root path: the mean distance of the integrated root trajectories.", ""]  # fmt: skip
    out += ["## Codebook", "", f"| split | codes used (of {results['codebook']['size']}) | perplexity | tokens |",
            "|---|---:|---:|---:|"]  # fmt: skip
    for s in splits:
        c = results["codebook"][s]
        out.append(f"| {s.capitalize()} | {c['used']} | {c['perplexity']:.1f} | {c['tokens']} |")
    if results.get("velocity_by_kind"):
        within = lambda v: f"{round(v['within_25pct'] * len(v['ratio']))} of {len(v['ratio'])}"  # noqa: E731
        out += _kind_columns("Mean |velocity| of the reconstructions per kind (reconstructed / recorded)",
                             results["velocity_by_kind"], "ratio", {"kinds within 25 %": within})  # fmt: skip
    if results.get("judge_by_kind"):
        by_split = results["judge_by_kind"]
        shares = {"recorded": lambda v: f"{100 * v['recorded']:.1f} %",
                  "reconstructed": lambda v: f"{100 * v['rebuilt']:.1f} %"}  # fmt: skip
        out += _kind_columns("The independent judge on the reconstructions per kind (share named right)",
                             by_split, "per_kind", shares)  # fmt: skip
        wrong = {k: t for v in by_split.values() for k, t in v["taken_for"].items() if t is not None}
        if wrong:
            out += ["", "Taken for: " + ", ".join(f"{k} -> {t}" for k, t in sorted(wrong.items())) + "."]
    if results["describer_bleu"]:
        out += ["", f"## The describer on recorded and reconstructed motions (BLEU-4 rank 1; {results['describer']})",
                "", "| split | recorded | reconstructed | ratio | interval of the ratio |",
                "|---|---:|---:|---:|---:|"]  # fmt: skip
        level = None
        for s, b in results["describer_bleu"].items():
            a, r = b["recorded"][0], b["rebuilt"][0]
            interval = b.get("ratio")  # absent in the results of before the interval
            span = "-" if interval is None else f"{interval['low']:.3f} to {interval['high']:.3f}"
            level = interval["level"] if interval else level
            out.append(f"| {s.capitalize()} | {a:.4f} | {r:.4f} | {r / a if a else float('nan'):.3f} | {span} |")
        if level is not None:
            out += ["", f"Interval: {100 * level:.0f} % paired bootstrap over the split's motions (the same motions "
                    "drawn for both); a difference of two tokenizers inside it is what another draw of test motions "
                    "would move."]  # fmt: skip
    if results.get("describer_semantics"):
        out += ["", "## What the describer names right, recorded against reconstructed (rank 1)", "",
                "| split | motions | kind | side (named) | direction (named) | count (named) |",
                "|---|---|---:|---:|---:|---:|"]  # fmt: skip
        pct = lambda v: "-" if v is None else f"{100 * v:.1f} %"  # noqa: E731
        for s, pair in results["describer_semantics"].items():
            for name, a in pair.items():
                cells = [f"{pct(a[k])} ({a[k + '_named']})" for k in ("side", "direction", "count")]
                out.append(f"| {s.capitalize()} | {name} | {pct(a['kind'])} | " + " | ".join(cells) + " |")
    return "\n".join(out) + "\n"
