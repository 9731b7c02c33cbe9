"""Write a synthetic corpus as a KIT-ML release: a folder or a zip, byte-identical for a seed."""

from __future__ import annotations

import hashlib
import json
import multiprocessing
import os
import shutil
import tempfile
import zipfile
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from filelock import FileLock

from m2l_l2m.data.mmm import format_mmm
from m2l_l2m.data.synthetic.animate import action_duration, animate, motion_frames
from m2l_l2m.data.synthetic.animate_steps import animate_steps
from m2l_l2m.data.synthetic.language import describe, describe_steps
from m2l_l2m.data.synthetic.spec import MotionSpec
from m2l_l2m.data.synthetic.steps import is_held_out, sample_steps, sequence_kind, step_records
from m2l_l2m.data.text import tokenize
from m2l_l2m.errors import ConfigError

GENERATOR_VERSION = 3  # 2: root along the body's forward axis; 3: directions carried by the joint angles too
SIGNIFICANT_DIGITS = 6  # as the release files
ZIP_DATE = (1980, 1, 1, 0, 0, 0)


@dataclass(frozen=True)
class Preset:
    """Size and shape of a generated corpus.

    :ivar annotation_counts: probabilities of 1, 2, 3, 4 annotations for an annotated motion.
    :ivar p_sequence: share of motions of 2 or 3 steps (:mod:`~m2l_l2m.data.synthetic.steps`); 0: every
        motion one action, the records as before.
    :ivar wording: the annotations' wording (:data:`~m2l_l2m.data.synthetic.language.WORDINGS`):
        ``annotators`` adds KIT-ML annotators' forms (:mod:`~m2l_l2m.data.synthetic.annotators`); the
        motions are the same.
    """

    motions: int
    p_unannotated: float
    p_long: float
    annotation_counts: tuple[float, float, float, float] = (0.3, 0.35, 0.2, 0.15)
    p_sequence: float = 0.0
    wording: str = "grammar"


PRESETS: dict[str, Preset] = {
    "tiny": Preset(motions=60, p_unannotated=0.05, p_long=0.03),
    "small": Preset(motions=1000, p_unannotated=0.05, p_long=0.02),
    # Release 2016-10-10: 3,911 motions, 6,278 annotations, about a quarter not annotated yet.
    "kit": Preset(motions=3911, p_unannotated=0.265, p_long=0.015),
}
# the same corpora with motions of several steps (about 30 %, as in KIT-ML's test split): the
# single-step motions' generator unchanged, orders of steps held out of training (data/synthetic/steps.py)
PRESETS |= {f"{name}_steps": replace(p, p_sequence=0.3) for name, p in dict(PRESETS).items()}
# the same corpora (the same motions) with the annotators' wording beside the grammar's
PRESETS |= {f"{name}_annotators": replace(p, wording="annotators") for name, p in dict(PRESETS).items()}


@dataclass(frozen=True)
class GeneratedFile:
    name: str
    data: bytes


def check_arguments(preset: str, seed: int) -> Preset:
    if preset not in PRESETS:
        raise ConfigError(f"unknown preset {preset!r}; choose one of {', '.join(PRESETS)}")
    if not isinstance(seed, int) or seed < 0:
        raise ConfigError(f"seed must be a non-negative integer, got {seed!r}")
    return PRESETS[preset]


def motion_ids(preset: Preset, seed: int) -> list[str]:
    """Five-digit IDs, increasing with gaps (not consecutive), as in the release."""
    rng = np.random.default_rng([seed, 0])
    ids = 1 + np.cumsum(rng.integers(1, 4, size=preset.motions)) - 1
    return [f"{int(i):05d}" for i in ids]


def record_rng(seed: int, index: int) -> np.random.Generator:
    """The random stream of motion number ``index``: records are independent of each other."""
    return np.random.default_rng([seed, 1, index])


def record_spec(preset: Preset, seed: int, index: int) -> MotionSpec:
    """What motion number ``index`` shows, without drawing it."""
    return MotionSpec.sample(record_rng(seed, index), p_long=preset.p_long)


def _draw(preset: Preset, spec: MotionSpec, rng: np.random.Generator) -> tuple[Any, Callable[[], str], dict]:
    """(the motion, a function writing one annotation of it, its truth for the meta file) of a record
    that starts with ``spec``: one action, or with ``preset.p_sequence`` several steps."""
    if preset.p_sequence > 0 and rng.random() < preset.p_sequence:  # no draw without sequences: records as before
        steps, angles = sample_steps(spec, rng)
        motion, spans = animate_steps(steps, rng, angles)
        kinds = [s.kind for s in steps]
        truth = {**dict.fromkeys(spec.attributes()), "kind": sequence_kind(kinds),
                 "steps": step_records(steps, angles, spans), "held_out": is_held_out(kinds)}  # fmt: skip
        return motion, lambda: describe_steps(steps, rng, angles, preset.wording), truth
    return animate(spec, rng), lambda: describe(spec, rng, preset.wording), spec.attributes()


def generate_record(preset: Preset, seed: int, index: int, motion_id: str) -> list[GeneratedFile]:
    """The three files of motion number ``index``; depends only on (preset, seed, index)."""
    rng = record_rng(seed, index)
    spec = MotionSpec.sample(rng, p_long=preset.p_long)
    motion, say, truth = _draw(preset, spec, rng)
    if rng.random() < preset.p_unannotated:
        annotations: list[str] = []
    else:
        n = 1 + int(rng.choice(4, p=preset.annotation_counts))
        annotations = [say() for _ in range(n)]
    first_annotation_id = 1 + index * 4
    meta = {
        "motion_annotation_tool": {
            "id": index + 1,
            "annotation_ids": list(range(first_annotation_id, first_annotation_id + len(annotations))),
        },
        "source": {
            "institution": {"name": "m2l_l2m synthetic corpus", "identifier": "synthetic"},
            "database": {"identifier": "kit", "motion_id": index + 1, "motion_file_id": index + 1},
        },
        "nb_annotations": len(annotations),
        "annotation_perplexities": [round(float(rng.uniform(1.5, 12.0)), 4) for _ in annotations],
        "synthetic": {
            "generator_version": GENERATOR_VERSION,
            **truth,
            "long": spec.long,
            "duration": round(motion.duration, 2),
            "subject": spec.to_dict()["subject"],
        },
    }
    return [
        GeneratedFile(f"{motion_id}_mmm.xml", format_mmm(motion, SIGNIFICANT_DIGITS).encode()),
        GeneratedFile(f"{motion_id}_annotations.json", json.dumps(annotations).encode()),
        GeneratedFile(f"{motion_id}_meta.json", json.dumps(meta, indent=2).encode()),
    ]


def _generate_star(args: tuple[Preset, int, int, str]) -> list[GeneratedFile]:
    return generate_record(*args)


def iter_records(preset: Preset, seed: int, workers: int = 1) -> Iterator[list[GeneratedFile]]:
    """Every record's files in ID order; with ``workers`` > 1 made in parallel, same bytes."""
    jobs = [(preset, seed, i, mid) for i, mid in enumerate(motion_ids(preset, seed))]
    if workers <= 1:
        yield from map(_generate_star, jobs)
        return
    with multiprocessing.get_context("spawn").Pool(workers) as pool:
        yield from pool.imap(_generate_star, jobs, chunksize=8)


def generate_release(
    preset: str,
    seed: int,
    out: str | Path,
    as_zip: bool = False,
    force: bool = False,
    workers: int = 1,
    progress: Callable[[int, int], None] | None = None,
) -> Path:
    """Write a corpus to ``out`` (a folder; with ``as_zip`` a zip file, ``.zip`` added if missing).

    Files are streamed to disk one record at a time, so memory stays bounded for any preset.
    Writing goes to a temporary name first: a killed run leaves no half-written release behind.

    :raises FileExistsError: when ``out`` exists and is not empty, unless ``force``.
    :raises ValueError: for an unknown preset or a negative seed.
    """
    config = check_arguments(preset, seed)
    out = Path(out)
    if as_zip and out.suffix != ".zip":
        out = out.with_name(out.name + ".zip")
    if out.exists() and (out.is_file() or any(out.iterdir())):
        if not force:
            raise FileExistsError(f"{out} exists and is not empty; pass --force to overwrite it")
        shutil.rmtree(out) if out.is_dir() else out.unlink()
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    total = config.motions
    try:
        if as_zip:
            target = tmp / out.name
            top = out.stem
            # deflate level 1: 5x faster to write than the default 6 (0.24 s against 1.27 s for the
            # 26 MB of `tiny`), for a zip 16 % larger
            with zipfile.ZipFile(target, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=1) as archive:
                for done, files in enumerate(iter_records(config, seed, workers), start=1):
                    for f in files:
                        info = zipfile.ZipInfo(f"{top}/{f.name}", date_time=ZIP_DATE)
                        info.compress_type = zipfile.ZIP_DEFLATED
                        info.external_attr = 0o644 << 16
                        archive.writestr(info, f.data, compresslevel=1)
                    if progress:
                        progress(done, total)
            os.replace(target, out)
            tmp.rmdir()
        else:
            for done, files in enumerate(iter_records(config, seed, workers), start=1):
                for f in files:
                    (tmp / f.name).write_bytes(f.data)
                if progress:
                    progress(done, total)
            if out.exists():
                out.rmdir()
            os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out


def default_release_dir(preset: str, seed: int, root: str | Path = "outputs/data") -> Path:
    """Where ``ensure_release`` keeps a corpus: named by preset, seed and a hash of the preset's
    definition and the generator version, so that a changed generator never reuses a stale corpus."""
    fields = asdict(check_arguments(preset, seed))
    if not fields["p_sequence"]:
        del fields["p_sequence"]  # the corpora of one action per motion keep their folders
    if fields["wording"] == "grammar":
        del fields["wording"]  # and so do the corpora in the grammar's wording
    definition = json.dumps([GENERATOR_VERSION, fields], sort_keys=True)
    digest = hashlib.sha256(definition.encode()).hexdigest()[:8]
    return Path(root) / f"synthetic-{preset}-seed{seed}-{digest}"


def ensure_release(preset: str, seed: int, root: str | Path = "outputs/data", workers: int | None = None) -> Path:
    """The synthetic release under ``root``, generated on first use and reused afterwards."""
    check_arguments(preset, seed)
    out = default_release_dir(preset, seed, root)
    if out.is_dir() and any(out.iterdir()):
        return out
    n_workers = workers if workers is not None else (min(2, os.cpu_count() or 1) if preset == "kit" else 1)
    out.parent.mkdir(parents=True, exist_ok=True)
    # processes started together (a joblib sweep) take turns: the first writes the release (into a
    # temporary folder renamed into place), the others wait and then find it complete
    with FileLock(str(out) + ".lock"):
        if out.is_dir() and any(out.iterdir()):
            return out
        return generate_release(preset, seed, out, workers=n_workers)


def motion_frames_of(preset: Preset, seed: int, index: int) -> tuple[MotionSpec, int]:
    """What motion number ``index`` shows and its length in 100 Hz frames, without drawing it."""
    rng = record_rng(seed, index)
    spec = MotionSpec.sample(rng, p_long=preset.p_long)
    action = action_duration(spec, rng)
    return spec, motion_frames((float(rng.uniform(0.4, 1.0)), float(rng.uniform(0.4, 1.0))), action)


def preset_lengths(preset: str, seed: int = 0) -> list[tuple[int, int]]:
    """(motion frames at 100 Hz, words) of every annotation of a corpus like the preset's (its
    single-step motions: a ``_steps`` preset's sequences are counted as their first step), without
    drawing the motions (a second for ``kit``, against a minute to generate it): for benchmarks that
    need the corpus's length distribution.

    The motions' lengths are the generated ones exactly; how many annotations each has follows the
    preset's distribution, and their sentences come from the same grammar, drawn from a stream of
    their own (so they are not the generated corpus's sentences).
    """
    p = check_arguments(preset, seed)
    out = []
    for index in range(p.motions):
        spec, frames = motion_frames_of(p, seed, index)
        words_rng = np.random.default_rng([seed, 2, index])
        if words_rng.random() < p.p_unannotated:
            continue
        for _ in range(1 + int(words_rng.choice(4, p=p.annotation_counts))):
            out.append((frames, len(tokenize(describe(spec, words_rng)))))
    return out
