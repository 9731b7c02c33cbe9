"""Per-example oracles of the searches: the same searches one input and one hypothesis at a time,
written as plainly as possible, against which the batched library searches are checked."""

from __future__ import annotations

import torch

from m2l_l2m.decoding.sampling_beam_search import SampledBeamResult, _select, step_noise
from m2l_l2m.decoding.search import BeamResult, device_of, sort_hypotheses


def _expand(log_probs: torch.Tensor, finished: torch.Tensor, pad_id: int, banned: tuple[int, ...]) -> torch.Tensor:
    """Step log-probabilities [N, V] as candidates: a finished row offers only ``pad_id`` at 0."""
    lp = log_probs.clone()
    if banned:
        lp[:, list(banned)] = float("-inf")
    lp[finished] = float("-inf")
    lp[finished, pad_id] = 0.0
    return lp


def beam_search_reference(
    step,
    reorder,
    state,
    batch_size: int,
    width: int,
    max_length: int,
    sos_id: int,
    eos_id: int,
    pad_id: int = 0,
    length_penalty: float = 0.0,
) -> BeamResult:
    """The beam search, one input and one hypothesis at a time."""
    results = []
    for i in range(batch_size):
        one = reorder(state, torch.tensor([i], device=device_of(state)))
        results.append(_search_one(step, reorder, one, width, max_length, sos_id, eos_id, pad_id))
    longest = max(r[0].shape[1] for r in results)
    tokens = torch.stack([torch.nn.functional.pad(r[0], (0, longest - r[0].shape[1]), value=pad_id) for r in results])
    merged = BeamResult(
        tokens=tokens,
        lengths=torch.stack([r[1] for r in results]),
        scores=torch.stack([r[2] for r in results]),
        finished=torch.stack([r[3] for r in results]),
    )
    return sort_hypotheses(merged, length_penalty)


def _search_one(step, reorder, state, width, max_length, sos_id, eos_id, pad_id):  # noqa: ANN001, ANN202
    device = device_of(state)
    banned = tuple(sorted({pad_id, sos_id}))
    # each hypothesis: (tokens, score, state, finished, length); the start is one hypothesis
    beams = [([], 0.0, state, False, 0)] + [([], float("-inf"), state, False, 0)] * (width - 1)
    for _ in range(max_length):
        rows, states = [], []
        for tokens, score, st, done, _ in beams:
            last = torch.tensor([tokens[-1] if tokens else sos_id], device=device)
            log_probs, new_state = step(last, st)
            lp = _expand(log_probs, torch.tensor([done], device=device), pad_id, banned)[0]
            rows.append(score + lp)
            states.append(new_state)
        vocab = rows[0].shape[0]
        top_scores, flat = torch.cat(rows).topk(width)
        new_beams = []
        for score, index in zip(top_scores.tolist(), flat.tolist()):
            parent, token = divmod(index, vocab)
            tokens, _, _, done, length = beams[parent]
            new_beams.append((tokens + [token], score, states[parent], done or token == eos_id, length + (not done)))
        beams = new_beams
        if all(b[3] for b in beams):
            break
    steps = len(beams[0][0])
    return (
        torch.tensor([b[0] + [pad_id] * (steps - len(b[0])) for b in beams], dtype=torch.long, device=device),
        torch.tensor([b[4] for b in beams], dtype=torch.long, device=device),
        torch.tensor([b[1] for b in beams], device=device),
        torch.tensor([b[3] for b in beams], device=device),
    )


def sampling_beam_search_reference(
    propose,
    reorder,
    state,
    start: torch.Tensor,
    width: int,
    samples: int,
    max_length: int,
    noise_dims: int,
    seed: int = 0,
) -> SampledBeamResult:
    """The same search one input and one hypothesis at a time, drawing the same noise."""
    b, w = start.shape[0], width
    outputs = []
    for i in range(b):
        one = reorder(state, torch.tensor([i], device=start.device))
        beams = [([], 0.0, one)] + [([], float("-inf"), one)] * (w - 1)  # (frames, score, state)
        pool: list[tuple[float, list[torch.Tensor], bool]] = []
        for t in range(max_length):
            noise = step_noise(seed, t, b * w, samples, noise_dims)[i * w : (i + 1) * w].to(start.device)
            ranks, flags, proposals = [], [], []
            for k, (frames, score, st) in enumerate(beams):
                last = frames[-1][None] if frames else start[i : i + 1]
                cand, joint_ll, flag_ll, new_state = propose(last, st, noise[k : k + 1])
                ranks.append(score + joint_ll[0])
                flags.append(flag_ll[0])
                proposals.append((cand[0], new_state))
            rank = torch.cat(ranks)[None]
            total = rank + torch.cat(flags)[None]
            active = torch.cat([p[0][:, -1] > 0.5 for p in proposals])[None]
            alive_scores, alive_pos, ending = _select(rank, total, active, w)
            if len(pool) < w:
                for j in torch.nonzero(ending[0]).flatten().tolist():
                    pool.append((float(total[0, j]), beams[j // samples][0], True))
                pool = sorted(pool, key=lambda e: -e[0])[:w]
            new_beams = []
            for score, j in zip(alive_scores[0].tolist(), alive_pos[0].tolist()):
                frames, _, _ = beams[j // samples]
                cand, new_state = proposals[j // samples]
                new_beams.append((frames + [cand[j % samples]], score, new_state))
            beams = new_beams
            if len(pool) >= w and all(torch.isfinite(torch.tensor(e[0])) for e in pool):
                break
        if len(pool) < w:
            pool = sorted(pool + [(score, frames, False) for frames, score, _ in beams], key=lambda e: -e[0])[:w]
        outputs.append(pool)
    longest = max(1, max(len(e[1]) for pool in outputs for e in pool))
    features = start.shape[-1]
    frames = torch.zeros(b, w, longest, features, device=start.device)
    for i, pool in enumerate(outputs):
        for k, (_, fr, _) in enumerate(pool):
            if fr:
                frames[i, k, : len(fr)] = torch.stack(fr)
    return SampledBeamResult(
        frames=frames,
        lengths=torch.tensor([[len(e[1]) for e in pool] for pool in outputs], device=start.device),
        scores=torch.tensor([[e[0] for e in pool] for pool in outputs], device=start.device),
        finished=torch.tensor([[e[2] for e in pool] for pool in outputs], device=start.device),
    )
