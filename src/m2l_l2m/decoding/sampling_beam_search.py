"""The paper's sampling beam search over continuous frames (section 4.3), batched: how the
mixture-density model writes W ranked motions for a sentence."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import torch

from m2l_l2m.decoding.search import ReorderFn, S, start_scores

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
    :ivar joins: for motions joined from one motion per step
        (:func:`~m2l_l2m.decoding.step_composition.compose_steps`), per input and rank the frames
        where each step after the first begins (``[]`` for a motion of one step); None otherwise.
    """

    frames: torch.Tensor
    lengths: torch.Tensor
    scores: torch.Tensor
    finished: torch.Tensor
    joins: list[list[list[int]]] | None = None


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
    scores = start_scores(b, w, device)
    offsets = (torch.arange(b, device=device) * w)[:, None]
    pool = _empty_pool(b, w, device)
    done = torch.zeros(b, dtype=torch.bool, device=device)
    parents, chosen = [], []
    for t in range(max_length):
        noise = step_noise(seed, t, b * w, s, noise_dims).to(device)
        flat_candidates, rank, total, state = _candidates(propose, last, state, noise, scores)
        alive_scores, alive_pos, ending = _select(rank, total, flat_candidates[..., -1] > 0.5, w)
        ending &= ~done[:, None]
        parent_of = offsets + torch.div(torch.arange(w * s, device=device), s, rounding_mode="floor")[None]
        pool = _pool_insert(
            pool, total.masked_fill(~ending, float("-inf")), torch.full_like(parent_of, t - 1), parent_of,
            torch.ones_like(ending), w,
        )  # fmt: skip
        done |= torch.isfinite(pool["scores"]).all(dim=1)
        parent = (offsets + torch.div(alive_pos, s, rounding_mode="floor")).reshape(-1)
        last = flat_candidates.gather(1, alive_pos[..., None].expand(b, w, flat_candidates.shape[-1])).flatten(0, 1)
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
    return _pool_result(pool, parents, chosen)


def _candidates(
    propose: ProposeFn, last: torch.Tensor, state: S, noise: torch.Tensor, scores: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, S]:
    """One step's W*S candidates per input: their frames [B, W*S, F], their rank (score so far +
    the joints' log likelihood) and total (+ the flag's) [B, W*S], and the new state."""
    b, w = scores.shape
    candidates, joint_ll, flag_ll, state = propose(last, state, noise)
    s = candidates.shape[1]
    rank = (scores.reshape(-1, 1) + joint_ll).reshape(b, w * s)
    return candidates.reshape(b, w * s, -1), rank, rank + flag_ll.reshape(b, w * s), state


def _empty_pool(b: int, w: int, device: torch.device) -> dict[str, torch.Tensor]:
    """The finished hypotheses set aside, none yet: per input W entries [B, W] of their score,
    their last step, the row that holds it, and whether they ended by the flag."""
    return {
        "scores": torch.full((b, w), float("-inf"), device=device),
        "last_step": torch.full((b, w), -1, dtype=torch.long, device=device),
        "rows": torch.zeros((b, w), dtype=torch.long, device=device),
        "finished": torch.zeros((b, w), dtype=torch.bool, device=device),
    }


def _pool_result(
    pool: dict[str, torch.Tensor], parents: list[torch.Tensor], chosen: list[torch.Tensor]
) -> SampledBeamResult:
    """The pool's W entries per input with their frames, backtracked."""
    b, w = pool["scores"].shape
    frames = _backtrack_entries(parents, chosen, pool["rows"].reshape(-1), pool["last_step"].reshape(-1))
    return SampledBeamResult(
        frames=frames.reshape(b, w, frames.shape[1], -1),
        lengths=pool["last_step"] + 1,
        scores=pool["scores"],
        finished=pool["finished"],
    )
