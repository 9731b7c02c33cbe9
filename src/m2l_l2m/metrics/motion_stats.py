"""Statistics that tell a generated motion from a recorded one: duration, per-joint temporal spread,
speed and the dominant frequency of the moving joints, compared per motion kind; and the cycle
counter that reads how often a motion repeats. NumPy arrays in and out."""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from m2l_l2m.data.joints import KITML_JOINTS, NUM_JOINTS
from m2l_l2m.data.mirror import mirror_columns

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


def count_cycles(
    motion: np.ndarray, joint: int, hysteresis: float = 0.3, smooth: int = 3, start_below: bool = False
) -> int:
    """How many times a motion [T, J] repeats, read from one joint's curve: the upward crossings of
    its mean (after a ``smooth``-step moving average, 1 for none) with hysteresis, so that a crossing
    counts only after the curve went ``hysteresis`` of its std below the mean and then as far above
    it. With ``start_below`` the curve counts as below before its first step, so that a repetition
    that starts at the mean and rises (a sine from rest) counts too."""
    curve = _centred_curve(np.asarray(motion, dtype=np.float64)[:, joint], smooth)
    return 0 if curve is None else _crossings(curve, hysteresis)[int(start_below)]


def repetitions(crossings: int | np.ndarray, per: int) -> np.ndarray:
    """Repetitions from upward crossings (an int or [N]) at ``per`` crossings a repetition, halves
    up (``round()`` takes 2.5 to 2): the one reading the counter's fit and its reads share."""
    return np.floor(np.asarray(crossings) / per + 0.5)


def _centred_curve(x: np.ndarray, smooth: int) -> np.ndarray | None:
    """A joint's curve [T] after a ``smooth``-step moving average, less its mean (None under 3 steps)."""
    if x.shape[0] < 3:
        return None
    if smooth > 1:
        x = np.convolve(x, np.ones(smooth) / smooth, mode="same")[1:-1]
    return x - x.mean()


def _crossings(curve: np.ndarray, hysteresis: float) -> tuple[int, int]:
    """The upward crossings of a centred curve with hysteresis, without and with ``start_below``."""
    band = hysteresis * (curve.std() + 1e-9)
    # the curve's states outside the band, -1 below and +1 above, each run of one state kept once:
    # every +1 then follows a -1 and is a crossing, but a first +1 only with start_below
    states = np.sign(curve[np.abs(curve) > band])
    if states.size == 0:
        return 0, 0
    runs = states[np.concatenate([[True], states[1:] != states[:-1]])]
    rises = int((runs > 0).sum())
    return rises - int(runs[0] > 0), rises


@dataclass(frozen=True)
class CycleRule:
    """How :class:`CycleCounter` reads one kind: :func:`count_cycles` on ``joint`` (or on the same
    joint of the other side, where that one moves more in the motion), ``per`` crossings a repetition."""

    joint: int
    per: int
    smooth: int
    hysteresis: float
    start_below: bool


def side_partners(columns: int) -> np.ndarray:
    """[columns] the column of the same joint on the other side, for motions whose columns start with
    the 44 MMM joints in release order (further columns, the root block, and the body's middle
    joints are their own partners; fewer than 44 columns: every column its own)."""
    partners = np.arange(columns)
    if columns >= NUM_JOINTS:
        partners[:NUM_JOINTS] = mirror_columns(KITML_JOINTS)[0]
    return partners


class CycleCounter:
    """Reads how often a motion of a kind repeats: per kind, the :class:`CycleRule` (a joint among
    its most moving, the crossings per repetition, the smoothing, the hysteresis, where a curve
    starts) that reads best the recorded training motions whose counts are known. A one-sided kind
    (a wave with the left hand or the right) is read on the side that moves more in each motion. Fit
    on the training split, it is a judge like the kind judge."""

    SMOOTHING = (1, 3)
    HYSTERESIS = (0.1, 0.2, 0.3, 0.5)

    def __init__(self, candidates: int = 8) -> None:
        self.candidates = candidates
        self.rules: dict[str, CycleRule] = {}
        self.fit_accuracy: dict[str, float] = {}
        self.partners = np.zeros(0, dtype=np.int64)

    def fit(self, motions: Sequence[np.ndarray], kinds: Sequence[str], counts: Sequence[int | None]) -> CycleCounter:
        if motions:
            self.partners = side_partners(np.asarray(motions[0]).shape[1])
        for kind in sorted(set(kinds)):
            same = [m for m, k in zip(motions, kinds) if k == kind]
            known = [(m, c) for m, k, c in zip(motions, kinds, counts) if k == kind and c is not None]
            if not known:
                continue
            scored = []
            for joint in moving_joints(same, self.candidates):
                # the curves of the joint (or its partner, where that moves more) once per smoothing;
                # every band and start read from them, every crossings-per-repetition from those
                columns = [self._column(np.asarray(m), joint) for m, _ in known]
                truth = np.array([c for _, c in known])
                for smooth in self.SMOOTHING:
                    curves = [_centred_curve(np.asarray(m, dtype=np.float64)[:, col], smooth)
                              for (m, _), col in zip(known, columns)]  # fmt: skip
                    for hysteresis in self.HYSTERESIS:
                        crossings = np.array([(0, 0) if c is None else _crossings(c, hysteresis) for c in curves])
                        for per, start_below in itertools.product((1, 2), (False, True)):
                            reads = repetitions(crossings[:, int(start_below)], per)
                            hits = float(np.mean(reads == truth))
                            rule = CycleRule(joint, per, smooth, hysteresis, start_below)
                            # ties go to the rule least moved by jitter: fewer crossings a repetition,
                            # more smoothing, a wider band
                            scored.append((hits, -per, smooth, hysteresis, joint, start_below, rule))
            best = max(scored, key=lambda s: s[:6])
            self.rules[kind], self.fit_accuracy[kind] = best[-1], best[0]
        return self

    def count(self, motion: np.ndarray, kind: str) -> int | None:
        """The repetitions of a motion of ``kind``; None for a kind the counter was not fit on."""
        if kind not in self.rules:
            return None
        return self._read(motion, self.rules[kind])

    def _column(self, motion: np.ndarray, joint: int) -> int:
        """The column a rule on ``joint`` reads in ``motion`` [T, J]: the joint, or the same joint of
        the other side where that one moves more."""
        partner = int(self.partners[joint]) if joint < len(self.partners) else joint
        if partner != joint and motion[:, partner].std() > motion[:, joint].std():
            return partner
        return joint

    def _read(self, motion: np.ndarray, rule: CycleRule) -> int:
        x = np.asarray(motion)
        crossings = count_cycles(x, self._column(x, rule.joint), rule.hysteresis, rule.smooth, rule.start_below)
        return int(repetitions(crossings, rule.per))


def count_fidelity(
    counter: CycleCounter, generated: Sequence[np.ndarray], counts: Sequence[int | None], kinds: Sequence[str],
    recorded: Sequence[np.ndarray], recorded_kinds: Sequence[str], recorded_counts: Sequence[int | None],
) -> dict[str, float | int]:  # fmt: skip
    """For the inputs that name a count: how often ``counter`` reads that count from the generated
    motion, and, as the counter's own ceiling, from the recorded motions whose true count is known.

    :return: ``{"generated": share, "n": inputs with a count, "recorded": share, "n_recorded": ...}``.
    """

    def share(motions, wanted, of_kinds):  # noqa: ANN001, ANN202
        hits = [counter.count(m, k) == c for m, c, k in zip(motions, wanted, of_kinds)
                if c is not None and k in counter.rules]  # fmt: skip
        return (float(np.mean(hits)) if hits else float("nan")), len(hits)

    generated_share, n = share(generated, counts, kinds)
    recorded_share, n_recorded = share(recorded, recorded_counts, recorded_kinds)
    return {"generated": generated_share, "n": n, "recorded": recorded_share, "n_recorded": n_recorded}
