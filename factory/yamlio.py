"""YAML loading that remembers where each key came from, for `file:line:col` errors."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from factory.errors import InputError

KeyPath = tuple[str | int, ...]


class _PositionLoader(yaml.SafeLoader):
    """Safe loader that records the 1-based (line, col) of every mapping key and list item."""


def _record(loader: _PositionLoader, node: yaml.Node, path: KeyPath) -> None:
    loader.positions[path] = (node.start_mark.line + 1, node.start_mark.column + 1)
    if isinstance(node, yaml.MappingNode):
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                mark = key_node.start_mark
                raise yaml.MarkedYAMLError(
                    problem="mapping keys must be plain scalars", problem_mark=mark
                )
            key = key_node.value
            loader.positions[(*path, key)] = (
                key_node.start_mark.line + 1,
                key_node.start_mark.column + 1,
            )
            _record_children(loader, value_node, (*path, key))
    elif isinstance(node, yaml.SequenceNode):
        for index, item in enumerate(node.value):
            _record(loader, item, (*path, index))


def _record_children(loader: _PositionLoader, node: yaml.Node, path: KeyPath) -> None:
    if isinstance(node, yaml.MappingNode | yaml.SequenceNode):
        saved = loader.positions.get(path)
        _record(loader, node, path)
        if saved is not None:
            loader.positions[path] = saved  # keep the key's position, not the value's


class Located:
    """A parsed YAML document with the source position of each key path.

    Attributes:
        data: the document as plain Python objects (`yaml.safe_load` semantics).
        path: the file it came from, as given.
    """

    def __init__(self, data: Any, path: Path, positions: dict[KeyPath, tuple[int, int]]):
        self.data = data
        self.path = path
        self._positions = positions

    def where(self, keys: KeyPath) -> str:
        """Return `file:line:col` for the deepest recorded prefix of `keys`."""
        for end in range(len(keys), -1, -1):
            position = self._positions.get(tuple(keys[:end]))
            if position is not None:
                return f"{self.path}:{position[0]}:{position[1]}"
        return str(self.path)

    def error(self, keys: KeyPath, dotted: str, message: str) -> str:
        """Format one error line: `file:line:col: dotted.key: message`."""
        return f"{self.where(keys)}: {dotted}: {message}"


def load(path: Path | str, display: Path | str | None = None) -> Located:
    """Parse a YAML file safely, recording positions; syntax errors raise InputError.

    Args:
        path: the file to read.
        display: how to name the file in messages (defaults to `path` as given).
    """
    path = Path(path)
    shown = Path(display) if display is not None else path
    try:
        text = path.read_text()
    except OSError as exc:
        raise InputError(f"{shown}: cannot read ({exc.strerror.lower()})") from None
    loader = _PositionLoader(text)
    loader.positions = {}
    try:
        node = loader.get_single_node()
        if node is None:
            return Located(None, shown, {})
        _record(loader, node, ())
        data = loader.construct_document(node)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"{shown}:{mark.line + 1}:{mark.column + 1}" if mark else str(shown)
        raise InputError(f"{where}: invalid YAML ({exc.problem or exc.context})") from None
    except yaml.YAMLError as exc:
        raise InputError(f"{shown}: invalid YAML ({exc})") from None
    finally:
        loader.dispose()
    return Located(data, shown, loader.positions)
