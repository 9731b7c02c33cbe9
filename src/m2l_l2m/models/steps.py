"""Frames <-> decoder steps for a reduction factor r (Tacotron's "r frames per step").

A decoder step holds r consecutive frames: their r*J joints, then one active flag that is on when
the step's first frame is active. With r = 1 a step is a frame (joints then flag), the paper's model.
"""

from __future__ import annotations

import torch


def frames_to_steps(frames: torch.Tensor, lengths: torch.Tensor, r: int) -> tuple[torch.Tensor, torch.Tensor]:
    """[B, T, J+1] padded frames with true lengths [B] -> steps [B, ceil(T/r), r*J+1], step lengths [B].

    A step's joints are its r frames' joints in time order (zeros past the motion's end).
    """
    if r == 1:
        return frames, lengths
    b, steps, features = frames.shape
    groups = -(-steps // r)
    padded = torch.cat([frames, frames.new_zeros(b, groups * r - steps, features)], dim=1)
    joints = padded[..., :-1].reshape(b, groups, r * (features - 1))
    flag = padded[:, ::r, -1:]
    return torch.cat([joints, flag], dim=-1), -(-lengths // r)


def steps_to_frames(steps: torch.Tensor, step_lengths: torch.Tensor, r: int) -> tuple[torch.Tensor, torch.Tensor]:
    """[..., G, r*J+1] steps with lengths [...] -> frames [..., G*r, J+1] (the step's flag on each of
    its frames) and frame lengths r * step_lengths: a generated motion's length is a multiple of r."""
    if r == 1:
        return steps, step_lengths
    *lead, groups, features = steps.shape
    joints = steps[..., :-1].reshape(*lead, groups * r, (features - 1) // r)
    flag = steps[..., -1:].repeat_interleave(r, dim=-2)
    return torch.cat([joints, flag], dim=-1), step_lengths * r


def frame_joint_mask(lengths: torch.Tensor, groups: int, r: int, joints: int) -> torch.Tensor:
    """Per-dimension mask [B, groups, r*J] of the joints that belong to real frames (t < length)."""
    t = torch.arange(groups * r, device=lengths.device)
    active = (t[None, :] < lengths[:, None]).reshape(-1, groups, r, 1)
    return active.expand(-1, groups, r, joints).reshape(-1, groups, r * joints)
