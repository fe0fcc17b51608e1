"""Running a policy's action chunks one control step at a time, and its observation history.

Two ways to execute H-step chunks, chosen by `PolicyConfig.chunk_execution`:
`OpenLoop` runs the first n actions of a chunk before asking for the next (n = H is
pure open loop); `TemporalEnsemble` asks for a chunk every step and executes, for the
current step, the weighted mean of every live chunk's action for it, with weights
`exp(-coeff * i)` over the chunks from the oldest (i = 0) to the newest, as ACT does.
"""

from __future__ import annotations

from collections import deque

import torch


class OpenLoop:
    """Execute n actions of each chunk open loop."""

    def __init__(self, n_action_steps: int):
        self.n = n_action_steps
        self._queue: deque[torch.Tensor] = deque()

    def reset(self) -> None:
        """Drop queued actions."""
        self._queue.clear()

    def needs_chunk(self) -> bool:
        """Whether a new chunk must be predicted before the next `pop`."""
        return not self._queue

    def push(self, chunk: torch.Tensor) -> None:
        """Queue the first n actions of a (B, H, na) chunk."""
        self._queue.extend(chunk[:, : self.n].unbind(1))

    def pop(self) -> torch.Tensor:
        """Return the (B, na) action of this step."""
        return self._queue.popleft()


class TemporalEnsemble:
    """Average the actions that overlapping chunks predict for the current step."""

    def __init__(self, coeff: float):
        self.coeff = coeff
        self._chunks: list[tuple[torch.Tensor, int]] = []  # (chunk (B, H, na), age), oldest first

    def reset(self) -> None:
        """Drop live chunks."""
        self._chunks.clear()

    def needs_chunk(self) -> bool:
        """Always: every step adds the newest chunk."""
        return True

    def push(self, chunk: torch.Tensor) -> None:
        """Add a (B, H, na) chunk predicted at this step."""
        self._chunks.append((chunk, 0))

    def pop(self) -> torch.Tensor:
        """Return the (B, na) ensembled action of this step and age every chunk by one."""
        actions = torch.stack([c[:, age] for c, age in self._chunks])  # (nchunk, B, na)
        weights = torch.exp(-self.coeff * torch.arange(len(actions), dtype=actions.dtype))
        action = (weights[:, None, None] * actions).sum(0) / weights.sum()
        self._chunks = [(c, age + 1) for c, age in self._chunks if age + 1 < c.shape[1]]
        return action


def make_executor(chunk_execution: str, n_action_steps: int, coeff: float):
    """Return the executor a config names (`open_loop` or `ensemble`)."""
    if chunk_execution == "ensemble":
        return TemporalEnsemble(coeff)
    return OpenLoop(n_action_steps)


class History:
    """The last K steps of each observation key, the first step repeated until K are seen.

    With `first_step`, each window also starts with the episode's first step (K + 1 steps),
    as the training windows of such a policy do.
    """

    def __init__(self, k: int, first_step: bool = False):
        self.k = k
        self.first_step = first_step
        self._steps: dict[str, deque[torch.Tensor]] = {}
        self._first: dict[str, torch.Tensor] = {}

    def reset(self) -> None:
        """Forget every step."""
        self._steps.clear()
        self._first.clear()

    def add(self, observation: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """Add one step's (B, ...) observations; return the (B, window, ...) window ending at it."""
        for key, value in observation.items():
            steps = self._steps.get(key)
            if steps is None:
                steps = self._steps[key] = deque([value] * self.k, maxlen=self.k)
                self._first[key] = value
            steps.append(value)
        window = {key: torch.stack(tuple(steps), dim=1) for key, steps in self._steps.items()}
        if self.first_step:
            window = {k: torch.cat([self._first[k][:, None], w], dim=1) for k, w in window.items()}
        return window
