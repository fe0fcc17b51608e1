"""The base of every policy config: a frozen dataclass that registers itself by type name.

`@PolicyConfig.register_subclass("bc")` over `@dataclass class BCConfig(PolicyConfig)`
makes `policy_config({"type": "bc", ...})` build it; an unknown type or field is a one-line
error naming the choices. Every config says which step keys it reads (`obs_keys`), its
history K and its chunk length H, so the harness can build its training windows and its
evaluation observations without knowing the policy.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

_REGISTRY: dict[str, type[PolicyConfig]] = {}


@dataclass(frozen=True, kw_only=True)
class PolicyConfig:
    """Fields every policy has.

    Args:
        history: K, observation steps the policy sees (the latest last).
        first_step: the window also holds the episode's first observation, before the K
            latest: where the episode began (the object at rest, the hand's start), which
            a rig has seen too. Without it, a hand holding an object up cannot tell how
            far it has lifted it: the heights of the object and the hand above the table
            depend on the object's size, which the latest steps do not show.
        horizon: H, actions per predicted chunk.
        chunk_execution: `open_loop` (run `n_action_steps` of a chunk, then predict again)
            or `ensemble` (predict every step and average the overlapping chunks' actions
            for this step with weights `exp(-ensemble_coeff * age)`, as ACT does).
        n_action_steps: actions of a chunk executed open loop (1 <= n <= H).
        ensemble_coeff: temporal ensembling decay per step of age (0: plain mean).
    """

    type: ClassVar[str] = ""

    # Data.
    history: int = 1
    first_step: bool = False
    horizon: int = 16
    # Inference.
    chunk_execution: Literal["open_loop", "ensemble"] = "open_loop"
    n_action_steps: int = 8
    ensemble_coeff: float = 0.01

    def __post_init__(self):
        if self.history < 1 or self.horizon < 1:
            raise ValueError(
                f"history: got {self.history} and horizon: got {self.horizon} (expected >= 1)"
            )
        if self.chunk_execution not in ("open_loop", "ensemble"):
            raise ValueError(
                f"chunk_execution: got {self.chunk_execution!r} (expected 'open_loop' or "
                "'ensemble')"
            )
        if not 1 <= self.n_action_steps <= self.horizon:
            raise ValueError(
                f"n_action_steps: got {self.n_action_steps} for horizon {self.horizon} "
                "(expected 1 <= n_action_steps <= horizon)"
            )

    @property
    def window(self) -> int:
        """Observation steps per window: K, and the episode's first step if it is kept."""
        return self.history + int(self.first_step)

    @property
    def obs_keys(self) -> tuple[str, ...]:
        """Step keys of the dataset the policy reads as observations."""
        raise NotImplementedError

    @classmethod
    def register_subclass(cls, name: str):
        """Register a config class under a policy type name (decorator)."""

        def decorate(sub: type[PolicyConfig]) -> type[PolicyConfig]:
            if name in _REGISTRY and _REGISTRY[name] is not sub:
                raise ValueError(f"policy type {name!r} is registered twice")
            sub.type = name
            _REGISTRY[name] = sub
            return sub

        return decorate

    def to_dict(self) -> dict[str, Any]:
        """Return the config as JSON-ready data, with its `type`."""
        return {"type": self.type, **dataclasses.asdict(self)}


def policy_types() -> list[str]:
    """Return the registered policy type names."""
    return sorted(_REGISTRY)


def policy_config(data: dict[str, Any]) -> PolicyConfig:
    """Build a policy config from data such as `{"type": "bc", "history": 5}`.

    Raises:
        ValueError: no or an unknown type, an unknown field, or a bad value.
    """
    data = dict(data)
    name = data.pop("type", None)
    if name not in _REGISTRY:
        raise ValueError(f"type: got {name!r} (expected one of {', '.join(policy_types())})")
    cls = _REGISTRY[name]
    known = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise ValueError(
            f"{unknown[0]}: unknown field of policy {name!r} (expected one of "
            f"{', '.join(sorted(known))})"
        )
    for key, value in data.items():  # JSON and YAML give lists where the config has tuples
        if isinstance(value, list):
            data[key] = tuple(value)
    return cls(**data)
