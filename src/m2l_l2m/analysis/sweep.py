"""Summaries of a Hydra multirun: each job's overrides and final metrics as a table (Markdown and
CSV), and the optimised metric against each swept parameter (PNG)."""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from m2l_l2m.analysis.figures import pyplot, save_figure
from m2l_l2m.errors import UsageError

STANDARD_METRICS = (
    "val/loss",
    *(f"val/bleu_rank{k}" for k in range(1, 6)),
    *(f"val/rt_bleu_rank{k}" for k in range(1, 6)),
    "train/loss_epoch",
)


@dataclass
class Job:
    """One job folder of a multirun."""

    name: str
    overrides: dict[str, Any]
    status: str  # finished | failed | unfinished (no metrics.json: killed, or still running)
    metrics: dict[str, float] = field(default_factory=dict)
    epochs: int | None = None
    optimized_metric: str | None = None
    error: str | None = None


def parse_override(item: str) -> tuple[str, Any]:
    """``key=value`` with the value read as YAML (numbers, null, lists).

    >>> parse_override("model.optim.lr=0.001"), parse_override("trainer.gradient_clip_val=null")
    (('model.optim.lr', 0.001), ('trainer.gradient_clip_val', None))
    """
    key, sep, value = item.partition("=")
    if not sep:
        raise UsageError(f"not a key=value override: {item!r}")
    try:
        parsed = yaml.safe_load(value)
    except yaml.YAMLError:
        parsed = value
    return key.lstrip("+~"), parsed


def read_job(folder: Path) -> Job:
    overrides_file = folder / ".hydra" / "overrides.yaml"
    overrides = dict(parse_override(o) for o in (yaml.safe_load(overrides_file.read_text()) or []))
    metrics_file = folder / "metrics.json"
    if not metrics_file.is_file():
        return Job(folder.name, overrides, "unfinished")
    try:
        payload = json.loads(metrics_file.read_text())
    except json.JSONDecodeError as err:
        return Job(folder.name, overrides, "failed", error=f"{metrics_file}: unreadable ({err})")
    return Job(folder.name, overrides, payload.get("status", "finished"), payload.get("metrics", {}),
               payload.get("epochs"), payload.get("optimized_metric"), payload.get("error"))  # fmt: skip


def read_sweep(sweep_dir: str | Path) -> list[Job]:
    """Every job folder (one with ``.hydra/overrides.yaml``) of a multirun folder, in job order."""
    sweep_dir = Path(sweep_dir)
    if not sweep_dir.is_dir():
        raise FileNotFoundError(f"no such sweep folder: {sweep_dir}")
    folders = [p for p in sweep_dir.iterdir() if (p / ".hydra" / "overrides.yaml").is_file()]
    if not folders:
        raise FileNotFoundError(f"{sweep_dir} holds no job folders (<job>/.hydra/overrides.yaml): is it a multirun?")
    numbered = sorted((p for p in folders if p.name.isdigit()), key=lambda p: int(p.name))
    return [read_job(p) for p in numbered + sorted(p for p in folders if not p.name.isdigit())]


def swept_parameters(jobs: Sequence[Job]) -> list[str]:
    """Overrides whose value differs between jobs, in the order they first appear."""
    keys: list[str] = []
    for job in jobs:
        keys += [k for k in job.overrides if k not in keys]
    return [k for k in keys if len({json.dumps(j.overrides.get(k), default=str) for j in jobs}) > 1]


def direction_of(metric: str) -> str:
    """The way to optimise a metric: losses down, everything else (BLEU) up.

    >>> direction_of("val/loss"), direction_of("val/bleu_rank1")
    ('minimize', 'maximize')
    """
    return "minimize" if "loss" in str(metric) else "maximize"


def summary_rows(jobs: Sequence[Job], metric: str) -> tuple[list[str], list[list[Any]]]:
    """(columns, rows): job, status, swept parameters, the optimised metric, the other standard
    metrics the jobs logged, epochs; best job first (failed and unfinished ones last)."""
    params = swept_parameters(jobs)
    logged = [m for m in STANDARD_METRICS if m != metric and any(m in j.metrics for j in jobs)]
    columns = ["job", "status", *params, metric, *logged, "epochs"]

    def key(job: Job) -> tuple[int, float]:
        value = job.metrics.get(metric)
        if value is None or math.isnan(value):
            return (1, 0.0)
        return (0, value if direction_of(metric) == "minimize" else -value)

    rows = []
    for job in sorted(jobs, key=key):
        status = job.status if not job.error else f"{job.status}: {job.error}"
        rows.append([job.name, status, *(job.overrides.get(p) for p in params), job.metrics.get(metric),
                     *(job.metrics.get(m) for m in logged), job.epochs])  # fmt: skip
    return columns, rows


def _cell(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.4g}"
    return " ".join(str(value).split()).replace("|", "\\|")  # one line: errors can span several


def markdown_table(columns: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """
    >>> print(markdown_table(["a", "b"], [[1, 0.123456], [None, "x"]]))
    | a | b |
    |---|---|
    | 1 | 0.1235 |
    | - | x |
    """
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(_cell(v) for v in row) + " |" for row in rows]
    return "\n".join(lines)


def plot_parameter(jobs: Sequence[Job], param: str, metric: str, path: Path) -> Path:
    """The metric of each finished job against one swept parameter (numbers on a numeric axis,
    logarithmic when they span more than a decade; anything else as categories)."""
    plt = pyplot()
    points = [(j.overrides.get(param), j.metrics[metric]) for j in jobs
              if metric in j.metrics and not math.isnan(j.metrics[metric])]  # fmt: skip
    fig, ax = plt.subplots(figsize=(5, 3.6))
    numeric = points and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x, _ in points)
    if numeric:
        xs = [float(x) for x, _ in points]
        ax.scatter(xs, [y for _, y in points], s=22)
        if min(xs) > 0 and max(xs) / min(xs) > 10:
            ax.set_xscale("log")
            ax.minorticks_off()
        distinct = sorted(set(xs))
        if len(distinct) <= 8:  # a grid: label its values, not matplotlib's round numbers
            ax.set_xticks(distinct, [f"{x:g}" for x in distinct])
    else:
        labels = sorted({str(x) for x, _ in points})
        ax.scatter([labels.index(str(x)) for x, _ in points], [y for _, y in points], s=22)
        ax.set_xticks(range(len(labels)), labels)
    ax.set_xlabel(param)
    ax.set_ylabel(metric)
    ax.set_title(f"{metric} of {len(points)} jobs against {param}", fontsize=9)
    ax.grid(alpha=0.3)
    return save_figure(fig, path)


def summarize(sweep_dir: str | Path, metric: str | None = None, out_dir: str | Path | None = None) -> dict[str, Any]:
    """Write ``summary.md``, ``summary.csv`` and ``summary_<param>.png`` (one per swept parameter)
    into ``out_dir`` (default: the sweep folder). The metric defaults to the jobs' optimised metric.

    :return: ``{"metric", "markdown", "files", "jobs"}``.
    """
    jobs = read_sweep(sweep_dir)
    metric = metric or next((j.optimized_metric for j in jobs if j.optimized_metric), None) or "val/loss"
    out = Path(out_dir or sweep_dir)
    out.mkdir(parents=True, exist_ok=True)
    columns, rows = summary_rows(jobs, metric)
    counts = {s: sum(j.status == s for j in jobs) for s in ("finished", "failed", "unfinished")}
    header = (f"# Sweep {Path(sweep_dir).name}: {len(jobs)} jobs ({counts['finished']} finished, "
              f"{counts['failed']} failed, {counts['unfinished']} unfinished), by {metric}\n\n")  # fmt: skip
    markdown = header + markdown_table(columns, rows) + "\n"
    (out / "summary.md").write_text(markdown)
    with (out / "summary.csv").open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(columns)
        writer.writerows([["" if v is None else v for v in row] for row in rows])
    files = [out / "summary.md", out / "summary.csv"]
    for param in swept_parameters(jobs):
        files.append(plot_parameter(jobs, param, metric, out / f"summary_{param.replace('/', '_')}.png"))
    return {"metric": metric, "markdown": markdown, "files": files, "jobs": jobs}
