"""The token model's phase inputs and their detectors: where a decoder step is in its sequence
(the progress), in the count its sentence names (the count's phase, over the whole motion or over
the action's span), and, where no count is named, in the motion's own period (the pace). The
detectors find a recording's action span and period; the heads' targets and readings convert
between spans, rest shares, periods and cycles."""

from __future__ import annotations

from typing import Protocol

import torch
from torch import nn

PROGRESS_FEATURES = 2
"""Inputs the progress adds to a decoder step (:func:`progress_features`)."""
COUNT_FEATURES = 3
"""Inputs the named count adds (:func:`count_phase_features`)."""


class PhaseFlags(Protocol):
    """Which phase inputs a decoder reads (a :class:`~m2l_l2m.models.m2l.M2LConfig`)."""

    progress_input: bool
    count_input: bool
    span_input: bool


def phase_inputs(
    flags: PhaseFlags, elapsed: torch.Tensor, total: torch.Tensor, counts: torch.Tensor | None,
    span: torch.Tensor | None,
) -> torch.Tensor:  # fmt: skip
    """A decoder step's inputs beside token and context, [..., PROGRESS_FEATURES (+ COUNT_FEATURES)],
    from [...] tensors: tokens ``elapsed``, the sequence's ``total``, the named ``counts`` (for the
    count input) and the action's ``span`` [..., 2] (for the span input)."""
    extras = [progress_features(elapsed, total)] if flags.progress_input else []
    if flags.count_input:
        if counts is None:
            raise ValueError("a decoder with the count input needs each sentence's named count (counts)")
        if flags.span_input and span is None:
            raise ValueError("a decoder with the span input needs each sequence's action span (spans)")
        extras.append(count_phase_features(elapsed, total, counts, span if flags.span_input else None))
    return torch.cat(extras, dim=-1)


def paced_counts(named: torch.Tensor, cycles: torch.Tensor) -> torch.Tensor:
    """The count the phase input runs by [B]: the sentence's ``named`` count [B], else the motion's
    own ``cycles`` [B] over the action (0: no cycle)."""
    return torch.where(named > 0, named, cycles.to(named))


def progress_features(elapsed: torch.Tensor, total: torch.Tensor) -> torch.Tensor:
    """[t / L, (L - t) / L] for steps done t and length L (both [...], in steps): [..., 2]."""
    total = total.clamp(min=1)
    return torch.stack([elapsed / total, (total - elapsed) / total], dim=-1)


def count_phase_features(
    elapsed: torch.Tensor, total: torch.Tensor, counts: torch.Tensor, span: torch.Tensor | None = None
) -> torch.Tensor:
    """Where a motion that repeats ``counts`` times is after t steps: [sin 2 pi phi, cos 2 pi phi,
    named], named 1 where a count is named (counts > 0; 0 gives [0, 1, 0]). Without ``span`` the
    repetitions spread evenly over the motion's length L: phi = counts * t / L; with ``span`` [..., 2]
    (the steps where the action starts and ends, s and e) over the action alone: phi = counts *
    clamp((t - s) / (e - s), 0, 1), still before the action and after it. Other inputs [...]: [..., 3]."""
    if span is None:
        fraction = elapsed / total.clamp(min=1)
    else:
        start, end = span.unbind(-1)
        fraction = ((elapsed - start) / (end - start).clamp(min=1)).clamp(0, 1)
    phase = 2 * torch.pi * counts * fraction
    return torch.stack([torch.sin(phase), torch.cos(phase), (counts > 0).to(phase)], dim=-1)


def action_span(frames: torch.Tensor, lengths: torch.Tensor, stride: int = 1, threshold: float = 0.4) -> torch.Tensor:
    """Where each motion's action lies, in steps of ``stride`` frames: [B, 2] float (start, end) with
    0 <= start < end <= ceil(length / stride).

    The action is the frames whose speed (the mean |difference| of ``frames`` [B, T, F] to the next
    frame, over a 3-frame average) exceeds ``threshold`` of the motion's highest speed: from the
    first such frame to the one after the last. A still motion (or one of fewer than 2 frames) is all
    action. On the small synthetic corpus's validation motions 0.4 finds rests of 4-10 frames
    before and after the action, as drawn (0.4-1.0 s at 10 Hz); 0.2 takes the subject's slow
    wander for movement.
    """
    b, t, _ = frames.shape
    if t < 2:
        steps = (-(-lengths // stride)).to(frames.dtype)
        return torch.stack([torch.zeros_like(steps), steps.clamp(min=1)], dim=-1)
    pairs = torch.arange(t - 1, device=frames.device)[None, :] < (lengths[:, None] - 1)
    speed = (frames[:, 1:] - frames[:, :-1]).abs().mean(-1) * pairs  # [B, T-1]: frame i to i+1
    speed = torch.nn.functional.avg_pool1d(speed[:, None], 3, stride=1, padding=1, count_include_pad=False)[:, 0]
    speed = speed * pairs  # padding never moves
    peak = speed.amax(dim=1, keepdim=True)
    moving = (speed > threshold * peak) & (peak > 0)
    index = torch.arange(t - 1, device=frames.device, dtype=frames.dtype)[None, :].expand(b, -1)
    first = torch.where(moving, index, torch.full_like(index, float("inf"))).amin(dim=1)
    last = torch.where(moving, index, torch.full_like(index, -1.0)).amax(dim=1) + 2  # the frame after it
    still = ~moving.any(dim=1)
    first = torch.where(still, torch.zeros_like(first), first)
    last = torch.where(still, lengths.to(frames.dtype), torch.minimum(last, lengths.to(frames.dtype)))
    return span_in_steps(torch.stack([first, last], dim=-1), lengths, stride)


def span_in_steps(span: torch.Tensor, lengths: torch.Tensor, stride: int) -> torch.Tensor:
    """A span of frames [B, 2] (start, end) of motions of ``lengths`` [B] frames -> the same span in
    steps of ``stride`` frames, as :func:`action_span` gives it: the steps that hold any of its
    frames, at least one, within ceil(length / stride). ``span_in_steps(action_span(f, l), l, s)``
    equals ``action_span(f, l, s)``: one measure of the frames serves every stride."""
    steps = (-(-lengths // stride)).to(span.dtype)
    start = (span[:, 0] / stride).floor()
    end = torch.maximum(torch.minimum((span[:, 1] / stride).ceil(), steps), start + 1)
    return torch.stack([start, end], dim=-1)


def motion_period(
    frames: torch.Tensor, lengths: torch.Tensor, span: torch.Tensor | None = None,
    max_lag: int = 40, threshold: float = 0.3,
) -> torch.Tensor:  # fmt: skip
    """The period of each motion's cycle, in frames: [B] float, 0 where it has none.

    The first peak (at a lag of at least 2 frames, sub-frame by a parabola through it) of the
    autocorrelation of ``frames`` [B, T, F] (less their mean, summed over features) over the frames
    ``span`` [B, 2] (start, end; all ``lengths`` [B] when None) whose height exceeds ``threshold``,
    at a lag that fits 1.5 times into the span; up to ``max_lag`` frames (4 s at 10 Hz: the
    slowest repetition of the synthetic corpus is 3.3 s, 3.0 s at a subject's tempo of 0.9). A
    motion that does one thing once (a turn, a push, one kick) has no such peak. On the small
    synthetic corpus's training motions it finds the period of 93-99 % of the gaits and of the
    counted motions that repeat 2-5 times (72 % of the stomps done twice, all others), within
    0.91-1.07 of the generator's (median per kind and count), and none for turns, pushes and
    single repetitions but a single jump (a peak at 0.6 of its period: the landing's bounce).
    """
    b, t, _ = frames.shape
    index = torch.arange(t, device=frames.device)
    if span is None:
        span = torch.stack([torch.zeros_like(lengths), lengths], dim=-1)
    span = span.to(frames)
    inside = (index[None, :] >= span[:, :1]) & (index[None, :] < span[:, 1:]) & (index[None, :] < lengths[:, None])
    inside = inside.to(frames)
    n = inside.sum(1)
    mean = (frames * inside[..., None]).sum(1) / n.clamp(min=1)[:, None]
    x = (frames - mean[:, None]) * inside[..., None]
    variance = (x * x).sum((1, 2)) / n.clamp(min=1)
    top = max(0, min(max_lag, t - 1))
    if top < 3:
        return frames.new_zeros(b)
    lags = torch.arange(1, top + 1, device=frames.device)
    pairs = torch.stack([(inside[:, :-lag] * inside[:, lag:]).sum(1) for lag in lags.tolist()], dim=1)
    products = torch.stack([(x[:, :-lag] * x[:, lag:]).sum((1, 2)) for lag in lags.tolist()], dim=1)
    ac = products / pairs.clamp(min=1) / variance.clamp(min=1e-9)[:, None]  # [B, lags]
    left = torch.cat([ac[:, :1], ac[:, :-1]], dim=1)
    right = torch.cat([ac[:, 1:], ac[:, -1:]], dim=1)
    peak = (ac >= left) & (ac > right) & (ac > threshold) & (lags[None, :] >= 2) & (1.5 * lags[None, :] <= n[:, None])
    peak[:, -1] = False  # a peak needs a lag on either side
    position = torch.arange(top, device=frames.device)[None, :].expand(b, -1)
    first = torch.where(peak, position, torch.full_like(position, top)).amin(dim=1)
    found = first < top
    i = first.clamp(1, top - 2)
    before, at, after = (ac.gather(1, (i + d)[:, None])[:, 0] for d in (-1, 0, 1))
    shift = ((before - after) / (2 * (before - 2 * at + after)).clamp(max=-1e-6)).clamp(-0.5, 0.5)
    return torch.where(found, lags[i].to(frames) + shift, frames.new_zeros(b))


def action_cycles(period: torch.Tensor, span: torch.Tensor, stride: int = 1) -> torch.Tensor:
    """How many cycles of ``period`` [B] frames (0: none) fit the action ``span`` [B, 2] of steps of
    ``stride`` frames: [B] float, 0 where there is no period. Given to
    :func:`count_phase_features` as the count, the phase runs at the motion's own pace."""
    steps = (span[:, 1] - span[:, 0]).to(period)
    return torch.where(period > 0, steps * stride / period.clamp(min=1e-6), torch.zeros_like(period))


def rest_shares(spans: torch.Tensor, counts: torch.Tensor) -> torch.Tensor:
    """Action spans [B, 2] (start, end, in codes) of motions of ``counts`` [B] codes -> the shares of
    the codes before the action and after it [B, 2], what the rest head predicts."""
    total = counts.clamp(min=1).to(spans)
    return torch.stack([spans[:, 0], total - spans[:, 1]], dim=-1) / total[:, None]


def spans_from_rests(rests: torch.Tensor, totals: torch.Tensor) -> torch.Tensor:
    """The inverse of :func:`rest_shares` for lengths ``totals`` [B] (float): spans [B, 2]."""
    totals = totals.to(rests)
    return torch.stack([rests[:, 0] * totals, (1 - rests[:, 1]) * totals], dim=-1)


def cycles_from_pace(pace: torch.Tensor, spans: torch.Tensor) -> torch.Tensor:
    """The pace head's outputs [B, 2] (the logit that the motion has a cycle, its log period in
    codes) -> the cycles that fill the action ``spans`` [B, 2] (codes): [B], 0 where the head
    judges the motion to have no cycle (probability 0.5 or less)."""
    periodic = pace[:, 0] > 0
    cycles = (spans[:, 1] - spans[:, 0]).to(pace) / pace[:, 1].exp()
    return torch.where(periodic, cycles, torch.zeros_like(cycles))


def pace_loss(pace: torch.Tensor, cycle_codes: torch.Tensor) -> torch.Tensor:
    """The pace head's error: binary cross entropy of its logit against whether the recording has a
    cycle (``cycle_codes`` [B] > 0: its period in codes, :func:`~m2l_l2m.models.phases.motion_period`
    over the stride), plus the squared error of its log period on the motions that have one (a
    masked mean: no host sync; 0 where none has one)."""
    periodic = (cycle_codes > 0).to(pace)
    loss = nn.functional.binary_cross_entropy_with_logits(pace[:, 0], periodic)
    log_period = torch.where(cycle_codes > 0, cycle_codes.to(pace), torch.ones_like(pace[:, 1])).log()
    return loss + (((pace[:, 1] - log_period) ** 2) * periodic).sum() / periodic.sum().clamp(min=1)
