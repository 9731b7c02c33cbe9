"""Beam search over discrete tokens, batched, and a plain per-example version of the same search.

The search is the paper's (section 4.2): W hypotheses per input; at each step every live
hypothesis is expanded over the vocabulary and the W best of the W*V candidates survive; a
hypothesis that emits EOS is finished and kept aside unchanged (it competes with its final score
and is never expanded again); the search ends when all W are finished or at the maximum length.
A hypothesis's score is the sum of its step log-probabilities, EOS included.

Both implementations take a model only through two functions, so they serve any decoder:

- ``step(tokens [N], state) -> (log_probs [N, V], state)``
- ``reorder(state, index [N']) -> state`` (select rows of a state)
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

import torch

S = TypeVar("S")
StepFn = Callable[[torch.Tensor, S], tuple[torch.Tensor, S]]
ReorderFn = Callable[[S, torch.Tensor], S]


@dataclass
class BeamResult:
    """W hypotheses per input, best first.

    :ivar tokens: [B, W, L] int64 generated tokens (EOS included when emitted), then padding.
    :ivar lengths: [B, W] tokens per hypothesis, EOS included.
    :ivar scores: [B, W] total log-probabilities.
    :ivar finished: [B, W] True where the hypothesis ended in EOS (False: stopped at the maximum length).
    """

    tokens: torch.Tensor
    lengths: torch.Tensor
    scores: torch.Tensor
    finished: torch.Tensor


def length_normalised(scores: torch.Tensor, lengths: torch.Tensor, alpha: float) -> torch.Tensor:
    """GNMT length penalty: score / ((5 + length) / 6) ** alpha; alpha = 0 leaves scores as they are."""
    if alpha == 0.0:
        return scores
    return scores / ((5.0 + lengths.to(scores.dtype)) / 6.0) ** alpha


def _expand(log_probs: torch.Tensor, finished: torch.Tensor, pad_id: int, banned: tuple[int, ...]) -> torch.Tensor:
    """Step log-probabilities [N, V] as candidates: a finished row offers only ``pad_id`` at 0."""
    lp = log_probs.clone()
    if banned:
        lp[:, list(banned)] = float("-inf")
    lp[finished] = float("-inf")
    lp[finished, pad_id] = 0.0
    return lp


def limit_lengths(
    log_probs: torch.Tensor,
    t: int,
    inputs: torch.Tensor,
    eos_id: int,
    min_length: int | torch.Tensor = 0,
    stop_at: torch.Tensor | None = None,
) -> None:
    """In place, at step ``t``: EOS refused in the rows [N, V] of inputs ``inputs`` [N] that have not
    had ``min_length`` tokens (an int, or [B] per input), and the only choice in those that reached
    ``stop_at`` [B] (its own log-probability kept)."""
    if isinstance(min_length, torch.Tensor):
        log_probs[t < min_length[inputs], eos_id] = float("-inf")
    elif t < min_length:
        log_probs[:, eos_id] = float("-inf")
    if stop_at is not None:
        force = t >= stop_at[inputs]
        if bool(force.any()):
            eos = log_probs[force, eos_id]
            log_probs[force] = float("-inf")
            log_probs[force, eos_id] = torch.nan_to_num(eos, neginf=-1e4)  # finite even where EOS was refused


def _sort(result: BeamResult, length_penalty: float) -> BeamResult:
    """Order each input's hypotheses by (length-normalised) score, best first."""
    ranking = length_normalised(result.scores, result.lengths, length_penalty)
    order = ranking.argsort(dim=1, descending=True, stable=True)
    take = lambda t: t.gather(1, order) if t.dim() == 2 else t.gather(1, order[..., None].expand_as(t))  # noqa: E731
    return BeamResult(take(result.tokens), take(result.lengths), take(result.scores), take(result.finished))


def beam_search(
    step: StepFn,
    reorder: ReorderFn,
    state: S,
    batch_size: int,
    width: int,
    max_length: int,
    sos_id: int,
    eos_id: int,
    pad_id: int = 0,
    length_penalty: float = 0.0,
    lean: bool = True,
    min_length: int | torch.Tensor = 0,
    stop_at: torch.Tensor | None = None,
) -> BeamResult:
    """Batched beam search: all B inputs and W beams advance together as B*W rows.

    :param state: the decoding state of the B inputs (rows in input order); it is expanded to
        B*W rows here and reordered by index after each step.
    :param length_penalty: alpha of :func:`length_normalised` for the final ranking (0: off, as the paper).
    :param lean: less work for the same result: the first step runs once per input (its W rows are
        identical), and finished hypotheses leave the model's batch (their rows only carry PAD at no
        cost from then on; fairseq prunes whole finished inputs). ``False`` runs every row at every
        step (for tests and benchmarks).
    :param min_length: EOS is refused at the first ``min_length`` steps (0: never refused); a
        tensor [B] gives each input its own.
    :param stop_at: [B] per input the step at which EOS is the only choice (None: ``max_length`` only).
    """
    if width < 1 or max_length < 1:
        raise ValueError(f"width and max_length must be positive, got {width} and {max_length}")
    device = _device_of(state)
    b, w = batch_size, width
    rows = torch.arange(b, device=device).repeat_interleave(w)
    scores = torch.full((b, w), float("-inf"), device=device)
    scores[:, 0] = 0.0  # all beams start equal: expand only the first at step one
    last = torch.full((b * w,), sos_id, dtype=torch.long, device=device)
    finished = torch.zeros(b * w, dtype=torch.bool, device=device)
    lengths = torch.zeros(b * w, dtype=torch.long, device=device)
    offsets = (torch.arange(b, device=device) * w)[:, None]
    banned = tuple(sorted({pad_id, sos_id}))
    parents, choices = [], []  # per step: [B*W] parent rows and chosen tokens, backtracked at the end
    # A finished row offers one candidate, PAD at no cost. Only a row's own top W can survive, so
    # each row is cut to its top W before the per-input top W of W*W (same result as W*V, less work).
    frozen = torch.full((w,), float("-inf"), device=device)
    frozen[0] = 0.0
    held = None  # the rows (of B*W) whose state is held, in order; None: all of them
    for t in range(max_length):
        if t == 0 and lean:  # the W rows of an input are identical at the start: one step per input
            log_probs, state = step(last[::w], state)
            log_probs = log_probs.repeat_interleave(w, dim=0)
            state = reorder(state, rows)
        else:
            if t == 0:
                state = reorder(state, rows)
            log_probs, state = step(last if held is None else last[held], state)
        if log_probs.shape[-1] < w:
            raise ValueError(f"beam width {w} exceeds the vocabulary ({log_probs.shape[-1]} tokens)")
        log_probs[:, list(banned)] = float("-inf")
        if stop_at is not None or isinstance(min_length, torch.Tensor) or t < min_length:  # else nothing to limit
            inputs = (torch.arange(b * w, device=device) if held is None else held) // w
            limit_lengths(log_probs, t, inputs, eos_id, min_length, stop_at)
        row_lp, row_tokens = log_probs.topk(w, dim=1)
        if held is not None:  # rows that left the batch are finished: they offer PAD at no cost
            row_lp = frozen.expand(b * w, w).clone().index_copy_(0, held, row_lp)
            row_tokens = torch.full((b * w, w), pad_id, dtype=torch.long, device=device).index_copy_(
                0, held, row_tokens
            )
        if bool(finished.any()):
            row_lp = torch.where(finished[:, None], frozen, row_lp)
            row_tokens = row_tokens.masked_fill(finished[:, None], pad_id)
        candidates = (scores.reshape(-1, 1) + row_lp).reshape(b, w * w)
        scores, flat = candidates.topk(w, dim=1)
        parent = (offsets + torch.div(flat, w, rounding_mode="floor")).reshape(-1)
        last = row_tokens.reshape(b, w * w).gather(1, flat).reshape(-1)
        parent_finished = finished[parent]
        parents.append(parent)
        choices.append(last)
        lengths = lengths[parent] + (~parent_finished).long()
        finished = parent_finished | (last == eos_id)
        if bool(finished.all()):
            break
        if not lean or (held is None and not bool(finished.any())):
            state = reorder(state, parent)
            continue
        # lean: a finished row is never expanded again, so its state is not needed; a live row's
        # parent was live, so it is among the rows held
        live = torch.nonzero(~finished).reshape(-1)
        if held is None:
            source = parent[live]
        else:
            position = torch.full((b * w,), -1, dtype=torch.long, device=device)
            position[held] = torch.arange(held.shape[0], device=device)
            source = position[parent[live]]
        state = reorder(state, source)
        held = live
    tokens = _backtrack(parents, choices)
    result = BeamResult(
        tokens=tokens.reshape(b, w, -1),
        lengths=lengths.reshape(b, w),
        scores=scores,
        finished=finished.reshape(b, w),
    )
    return _sort(result, length_penalty)


def _backtrack(parents: list[torch.Tensor], choices: list[torch.Tensor]) -> torch.Tensor:
    """[N, steps] token histories of the final rows, from per-step parent pointers and tokens."""
    row = torch.arange(choices[-1].shape[0], device=choices[-1].device)
    columns = []
    for parent, token in zip(reversed(parents), reversed(choices)):
        columns.append(token[row])
        row = parent[row]
    return torch.stack(columns[::-1], dim=1)


def beam_search_reference(
    step: StepFn,
    reorder: ReorderFn,
    state: S,
    batch_size: int,
    width: int,
    max_length: int,
    sos_id: int,
    eos_id: int,
    pad_id: int = 0,
    length_penalty: float = 0.0,
) -> BeamResult:
    """The same search, one input and one hypothesis at a time (for tests and benchmarks)."""
    results = []
    for i in range(batch_size):
        one = reorder(state, torch.tensor([i], device=_device_of(state)))
        results.append(_search_one(step, reorder, one, width, max_length, sos_id, eos_id, pad_id))
    longest = max(r[0].shape[1] for r in results)
    tokens = torch.stack([torch.nn.functional.pad(r[0], (0, longest - r[0].shape[1]), value=pad_id) for r in results])
    merged = BeamResult(
        tokens=tokens,
        lengths=torch.stack([r[1] for r in results]),
        scores=torch.stack([r[2] for r in results]),
        finished=torch.stack([r[3] for r in results]),
    )
    return _sort(merged, length_penalty)


def _search_one(step, reorder, state, width, max_length, sos_id, eos_id, pad_id):  # noqa: ANN001, ANN202
    device = _device_of(state)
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


def _device_of(state: object) -> torch.device:
    if isinstance(state, torch.Tensor):
        return state.device
    if isinstance(state, (tuple, list)):
        for item in state:
            if isinstance(item, torch.Tensor):
                return item.device
    return torch.device("cpu")


# -- sampling beam search over continuous frames ------------------------------------------------------

ProposeFn = Callable[[torch.Tensor, S, torch.Tensor], tuple[torch.Tensor, torch.Tensor, torch.Tensor, S]]
"""``propose(last [N, F], state, noise [N, S, D]) -> (candidates [N, S, F], joint_ll [N, S], flag_ll [N, S], state)``.

The last feature of a frame is its sampled active flag (0 ends the hypothesis); ``joint_ll`` is the
log likelihood of the candidate's joints, ``flag_ll`` that of its sampled flag."""


@dataclass
class SampledBeamResult:
    """W generated sequences per input, best first.

    :ivar frames: [B, W, L, F] frames; after each sequence's end zeros (flag 0 included).
    :ivar lengths: [B, W] active frames per sequence.
    :ivar scores: [B, W] total log likelihood, the terminal (inactive) frame included.
    :ivar finished: [B, W] True where the flag was sampled off (False: stopped at the maximum length).
    """

    frames: torch.Tensor
    lengths: torch.Tensor
    scores: torch.Tensor
    finished: torch.Tensor


def step_noise(seed: int, step: int, rows: int, samples: int, dims: int) -> torch.Tensor:
    """The noise of one step for all rows, [rows, samples, dims] (2 uniforms, then normals), on the CPU.

    Seeded by (seed, step) alone, so a row's noise does not depend on how the search is batched.
    """
    g = torch.Generator().manual_seed(seed * 1_000_003 + step)
    return torch.cat([torch.rand(rows, samples, 2, generator=g), torch.randn(rows, samples, dims - 2, generator=g)], -1)


def _select(
    rank: torch.Tensor, total: torch.Tensor, active: torch.Tensor, width: int
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """One step's choice among the W*S candidates of each input (rows [B, W*S]).

    Candidates are ranked by ``rank`` (score so far + the joints' log likelihood): the flag is
    sampled, not optimised, so a hypothesis ends when its flag comes up off, at the rate the model
    predicts (ranking by the flag's likelihood too would almost never let one end).

    :param total: ``rank`` plus the log likelihood of the sampled flag (the hypotheses' scores).
    :return: (alive scores [B, W] and positions [B, W]: the W best candidates whose flag is on;
        ending [B, W*S] bool: candidates among the W best whose flag is off; they are set aside).
    """
    alive_rank, alive_pos = rank.masked_fill(~active, float("-inf")).topk(width, dim=1)
    alive_scores = total.gather(1, alive_pos).masked_fill(~torch.isfinite(alive_rank), float("-inf"))
    threshold = rank.topk(width, dim=1).values[:, -1:]
    ending = ~active & (rank >= threshold) & torch.isfinite(rank)
    return alive_scores, alive_pos, ending


def _pool_insert(
    pool: dict[str, torch.Tensor],
    scores: torch.Tensor,
    last_step: torch.Tensor,
    rows: torch.Tensor,
    finished: torch.Tensor,
    width: int,
) -> dict[str, torch.Tensor]:
    """Keep the ``width`` best of the pool and the new entries (all [B, M]) per input."""
    merged = {
        "scores": torch.cat([pool["scores"], scores], 1),
        "last_step": torch.cat([pool["last_step"], last_step], 1),
        "rows": torch.cat([pool["rows"], rows], 1),
        "finished": torch.cat([pool["finished"], finished], 1),
    }
    best = merged["scores"].topk(width, dim=1).indices
    return {k: v.gather(1, best) for k, v in merged.items()}


def _backtrack_entries(
    parents: list[torch.Tensor], frames: list[torch.Tensor], rows: torch.Tensor, last_step: torch.Tensor
) -> torch.Tensor:
    """[E, steps, F] frame histories of entries that end at ``last_step`` [E] in row ``rows`` [E]
    (-1: no frame); zeros after each entry's end."""
    steps = len(frames)
    features = frames[0].shape[-1] if frames else 1
    out = torch.zeros(rows.shape[0], max(steps, 1), features, device=rows.device)
    rows = rows.clone()
    for t in range(steps - 1, -1, -1):
        take = last_step >= t
        if bool(take.any()):
            out[take, t] = frames[t][rows[take]]
            rows[take] = parents[t][rows[take]]
    return out


def sampling_beam_search(
    propose: ProposeFn,
    reorder: ReorderFn,
    state: S,
    start: torch.Tensor,
    width: int,
    samples: int,
    max_length: int,
    noise_dims: int,
    seed: int = 0,
) -> SampledBeamResult:
    """Batched sampling beam search: B inputs x W hypotheses advance together as B*W rows; each row
    proposes S sampled frames scored by their log likelihood; per input the W best candidates whose
    active flag stays on continue. A candidate with the flag sampled off that ranks among the W best
    ends its hypothesis, which is set aside (its score includes the terminal frame); an input is done
    when W hypotheses have ended, or at ``max_length``, where the best live ones fill its W.

    Finished hypotheses must leave the beam rather than stay in it: frame log-densities are often
    positive, so a live hypothesis keeps gaining and would push every finished one out.

    :param start: [B, F] first decoder inputs. :param state: the B inputs' state (expanded here).
    :param noise_dims: D of the noise that ``propose`` takes per sample (:func:`step_noise`).
    """
    if width < 1 or samples < 1 or max_length < 1:
        raise ValueError(f"width, samples and max_length must be positive, got {width}, {samples}, {max_length}")
    b, w, s = start.shape[0], width, samples
    device = start.device
    state = reorder(state, torch.arange(b, device=device).repeat_interleave(w))
    last = start.repeat_interleave(w, dim=0)
    scores = torch.full((b, w), float("-inf"), device=device)
    scores[:, 0] = 0.0
    offsets = (torch.arange(b, device=device) * w)[:, None]
    pool = {
        "scores": torch.full((b, w), float("-inf"), device=device),
        "last_step": torch.full((b, w), -1, dtype=torch.long, device=device),
        "rows": torch.zeros((b, w), dtype=torch.long, device=device),
        "finished": torch.zeros((b, w), dtype=torch.bool, device=device),
    }
    done = torch.zeros(b, dtype=torch.bool, device=device)
    parents, chosen = [], []
    for t in range(max_length):
        noise = step_noise(seed, t, b * w, s, noise_dims).to(device)
        candidates, joint_ll, flag_ll, state = propose(last, state, noise)
        rank = (scores.reshape(-1, 1) + joint_ll).reshape(b, w * s)
        total = rank + flag_ll.reshape(b, w * s)
        features = candidates.shape[-1]
        flat_candidates = candidates.reshape(b, w * s, features)
        active = flat_candidates[..., -1] > 0.5
        alive_scores, alive_pos, ending = _select(rank, total, active, w)
        ending &= ~done[:, None]
        parent_of = offsets + torch.div(torch.arange(w * s, device=device), s, rounding_mode="floor")[None]
        pool = _pool_insert(
            pool, total.masked_fill(~ending, float("-inf")), torch.full_like(parent_of, t - 1), parent_of,
            torch.ones_like(ending), w,
        )  # fmt: skip
        done |= torch.isfinite(pool["scores"]).all(dim=1)
        parent = (offsets + torch.div(alive_pos, s, rounding_mode="floor")).reshape(-1)
        last = flat_candidates.gather(1, alive_pos[..., None].expand(b, w, features)).reshape(b * w, features)
        scores = alive_scores
        state = reorder(state, parent)
        parents.append(parent)
        chosen.append(last)
        if bool(done.all()):
            break
    if not bool(done.all()):  # the maximum length: the best live hypotheses fill each input's W
        rows = offsets + torch.arange(w, device=device)[None]
        live = scores.masked_fill(done[:, None], float("-inf"))
        pool = _pool_insert(
            pool, live, torch.full_like(rows, len(chosen) - 1), rows, torch.zeros_like(done[:, None].expand(b, w)), w
        )
    frames = _backtrack_entries(parents, chosen, pool["rows"].reshape(-1), pool["last_step"].reshape(-1))
    return SampledBeamResult(
        frames=frames.reshape(b, w, frames.shape[1], -1),
        lengths=pool["last_step"] + 1,
        scores=pool["scores"],
        finished=pool["finished"],
    )


def sampling_beam_search_reference(
    propose: ProposeFn,
    reorder: ReorderFn,
    state: S,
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
