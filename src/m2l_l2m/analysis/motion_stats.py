"""Statistics that tell a generated motion from a recorded one: duration, per-joint temporal spread,
speed and the dominant frequency of the moving joints; compared per motion kind. NumPy only."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

RATE_HZ = 10.0
MOVING_JOINTS = 8  # per kind, the joints with the largest temporal std in the recorded motions


def motion_statistics(motion: np.ndarray, joints: Sequence[int] | None = None) -> dict[str, float]:
    """One z-scored 10 Hz motion [T, J]: ``duration`` (s), ``temporal_std`` and ``mean_abs_velocity``
    (z units per 10 Hz step, means over ``joints``: all when None) and ``dominant_frequency`` (Hz, the
    peak of the mean amplitude spectrum of those joints, the constant term left out)."""
    x = np.asarray(motion, dtype=np.float64)
    cols = list(range(x.shape[1])) if joints is None else list(joints)
    x = x[:, cols]
    steps = x.shape[0]
    velocity = float(np.abs(np.diff(x, axis=0)).mean()) if steps > 1 else 0.0
    frequency = 0.0
    if steps >= 4:
        spectrum = np.abs(np.fft.rfft(x - x.mean(0), axis=0)).mean(1)
        frequency = float(np.fft.rfftfreq(steps, 1.0 / RATE_HZ)[1 + int(np.argmax(spectrum[1:]))])
    return {
        "duration": steps / RATE_HZ,
        "temporal_std": float(x.std(0).mean()),
        "mean_abs_velocity": velocity,
        "dominant_frequency": frequency,
    }


def moving_joints(motions: Sequence[np.ndarray], count: int = MOVING_JOINTS) -> list[int]:
    """The ``count`` joints with the largest mean temporal std over the given motions."""
    spread = np.mean([np.asarray(m).std(0) for m in motions], axis=0)
    return [int(j) for j in np.argsort(-spread)[:count]]


STAT_NAMES = ("duration", "temporal_std", "mean_abs_velocity", "dominant_frequency")


def _mean_statistics(motions: Sequence[np.ndarray], joints: Sequence[int]) -> dict[str, float]:
    """Each statistic's mean over the motions (each motion's statistics computed once)."""
    stats = [motion_statistics(m, joints) for m in motions]
    return {n: float(np.mean([st[n] for st in stats])) for n in STAT_NAMES}


def compare_by_kind(
    generated: Sequence[np.ndarray], generated_kinds: Sequence[str],
    recorded: Sequence[np.ndarray], recorded_kinds: Sequence[str],
) -> dict[str, dict]:  # fmt: skip
    """Per kind the mean of each statistic over generated and over recorded motions, on the kind's
    moving joints (chosen on the recorded motions), and their ratio generated / recorded.

    :return: ``{kind: {"n_generated", "n_recorded", "joints", "generated": {...}, "recorded": {...},
        "ratio": {...}}}``, and under ``"all"`` the ratios' summary: the share of kinds whose duration
        and mean |velocity| are within 25 % of the recorded ones.
    """
    out: dict[str, dict] = {}
    for kind in sorted(set(generated_kinds)):
        rec = [m for m, k in zip(recorded, recorded_kinds) if k == kind]
        gen = [m for m, k in zip(generated, generated_kinds) if k == kind]
        if not rec or not gen:
            continue
        joints = moving_joints(rec)
        g, r = (_mean_statistics(motions, joints) for motions in (gen, rec))
        ratio = {n: (g[n] / r[n] if r[n] > 0 else float("nan")) for n in STAT_NAMES}
        out[kind] = {"n_generated": len(gen), "n_recorded": len(rec), "joints": joints,
                     "generated": g, "recorded": r, "ratio": ratio}  # fmt: skip
    if out:
        within = {n: float(np.mean([abs(v["ratio"][n] - 1) <= 0.25 for v in out.values()]))
                  for n in ("duration", "mean_abs_velocity")}  # fmt: skip
        out["all"] = {"kinds_within_25pct": within}
    return out
