"""Named, versioned validation presets, with every constant overridable.

`dexgraspbench` reproduces the peer evaluator (JYChen18/DexGraspBench `main` @1e7a5a6):
0.1 kg object, kp 5, 10 x mass in six directions, 0.05 m / 15 degree thresholds, the
0.01 m initial penetration gate, `multiccd` pinned off (it is on by default since MuJoCo
3.8 and flips outcomes; off reproduces MuJoCo 3.3.3 flag for flag), its sign-unsafe
`2 acos(w)` angle check and no contact gate. Use it to compare with published numbers.

It builds the peer's scene (`peer_model`: the free joint and the weld on a massless root
body, the hand under it as the peer's XML places it, the peer's exclusions and ctrl
limits; the peer's gains come from each pack's `actuator_gains.dexgraspbench`) and pins the
MuJoCo options the peer leaves at their default to MuJoCo 3.3.3's values: `ccd_iterations`
50 (35 in 4.x) and constraint islands off (on by default since 3.3.6). The object's convex
pieces enter the scene in the order given; the peer's enter in `os.listdir` order, which its
file system decides, and the noslip solver visits contacts in geom order, so on a
many-piece object a grasp on the threshold follows that order: reproducing a peer run needs
the pieces in the order the peer's machine listed them.

`factory` is ours: the same physics, the sign-safe `2 acos(|w|)` angle check (a rotation
and its double cover `-q` read the same), a contact gate (at the grasp pose the thumb
tip and at least one other fingertip within 2 mm of the object), so a squeeze alone
cannot make a grasp that never touches the object pass (BODex issue #25), and the weld on
the pack's own root body with the vendor's exclusions and ctrl limits (the hand as a real
arm carries it).

`tabletop` is the peer's `tabletop_mocap` test on a real table under `factory` physics and
gates: the object rests on a table (a plane, top at z = 0) in a rest pose, its weight
(10 x mass, -z; gravity stays off for the mocap-driven hand, as the peer's) acts from the
first step, the hand runs pre-grasp -> grasp -> squeeze and then lifts 0.1 m (0.4 s per
segment), and 10 steps (0.04 s) later the object must be within 5 cm / 15 degrees of its
start pose raised by 0.1 m. Each grasp is validated in the most probable rest pose where
its hand clears the table by 5 mm at the operator's start (0.2 m back along the palm's
approach), the pre-grasp, the grasp and the squeeze; a grasp feasible in none fails with
reason `table`. It uses the hand packs' `factory` actuator gains.
"""

from __future__ import annotations

import dataclasses
import difflib
import typing
from collections.abc import Mapping
from typing import Any

from factory.sim.types import AngleCheck, Protocol

PRESETS: dict[str, Protocol] = {
    "dexgraspbench": Protocol(name="dexgraspbench", version="2"),
    "factory": Protocol(
        name="factory",
        version="2",
        angle_check=AngleCheck.ABS,
        contact_gate=True,
        peer_model=False,
    ),
    "tabletop": Protocol(
        name="tabletop",
        version="1",
        angle_check=AngleCheck.ABS,
        contact_gate=True,
        gains="factory",
        peer_model=False,
        table=True,
        lift_height=0.1,
        hold_blocks=1,
        hold_substeps=10,
    ),
}

_FIXED = ("name", "version")


def overridable() -> tuple[str, ...]:
    """Return the names of the constants a user may override."""
    return tuple(f.name for f in dataclasses.fields(Protocol) if f.name not in _FIXED)


def _coerce(key: str, value: Any, hint: Any) -> Any:
    """Convert one override to its field's type, or raise ValueError naming the key."""
    origin = typing.get_origin(hint)
    if hint is bool:
        if isinstance(value, bool):
            return value
        raise ValueError(f"overrides.{key}: got {value!r} (expected true or false)")
    if hint is int:
        if isinstance(value, int) and not isinstance(value, bool) and value >= 0:
            return value
        raise ValueError(f"overrides.{key}: got {value!r} (expected int >= 0)")
    if hint is float:
        if isinstance(value, int | float) and not isinstance(value, bool):
            return float(value)
        raise ValueError(f"overrides.{key}: got {value!r} (expected number)")
    if hint is AngleCheck:
        choices = [c.value for c in AngleCheck]
        if value in choices:
            return AngleCheck(value)
        raise ValueError(f"overrides.{key}: got {value!r} (expected {' or '.join(choices)})")
    if hint is str:
        if isinstance(value, str):
            return value
        raise ValueError(f"overrides.{key}: got {value!r} (expected string)")
    if origin is tuple:
        n = len(typing.get_args(hint))
        if (
            isinstance(value, list | tuple)
            and len(value) == n
            and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
        ):
            return tuple(float(v) for v in value)
        raise ValueError(f"overrides.{key}: got {value!r} (expected {n} numbers)")
    raise TypeError(f"protocol field {key!r} has no override rule")  # pragma: no cover


def get_preset(name: str, overrides: Mapping[str, Any] | None = None) -> Protocol:
    """Return a preset with overrides applied.

    Args:
        name: preset name, one of `PRESETS`.
        overrides: constant name -> value (YAML scalars or lists).

    Returns:
        The protocol. Its `name` stays the preset's; overrides are part of its value.

    Raises:
        ValueError: unknown preset, unknown constant or a value of the wrong type.

    """
    if name not in PRESETS:
        close = difflib.get_close_matches(name, list(PRESETS), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ValueError(f"unknown protocol {name!r} (expected {', '.join(PRESETS)}{hint})")
    base = PRESETS[name]
    hints = typing.get_type_hints(Protocol)
    changes = {}
    for key, value in (overrides or {}).items():
        if key not in overridable():
            close = difflib.get_close_matches(key, overridable(), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ValueError(
                f"overrides.{key}: unknown constant "
                f"(expected one of timestep, kp, object_mass, ...{hint})"
            )
        changes[key] = _coerce(key, value, hints[key])
    protocol = dataclasses.replace(base, **changes)
    for key in ("approach_waypoints", "approach_substeps", "hold_blocks", "hold_substeps"):
        if getattr(protocol, key) < 1:
            raise ValueError(f"overrides.{key}: got {getattr(protocol, key)!r} (expected int >= 1)")
    if protocol.integrator not in ("euler", "implicit", "implicitfast", "rk4"):
        raise ValueError(
            f"overrides.integrator: got {protocol.integrator!r} "
            "(expected euler, implicit, implicitfast or rk4)"
        )
    if protocol.cone not in ("elliptic", "pyramidal"):
        raise ValueError(f"overrides.cone: got {protocol.cone!r} (expected elliptic or pyramidal)")
    return protocol


def describe(protocol: Protocol) -> dict[str, Any]:
    """Return the protocol as a JSON-ready record (stored with every result)."""
    record = dataclasses.asdict(protocol)
    record["angle_check"] = protocol.angle_check.value
    return record
