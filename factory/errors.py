"""Errors a user can act on.

Every package raises these (or subclasses) with a one-line message in the form
`file:line[:col]: key: what is wrong (expected X)`; only `factory/cli/__init__.py` turns
them into exit codes.
"""

from __future__ import annotations


class FactoryError(Exception):
    """A failure the user can act on; printed as one line, exit code 1."""

    exit_code = 1


class InputError(FactoryError):
    """Bad input (spec, argument, file, hand pack, mesh); exit code 2, nothing written."""

    exit_code = 2

    def __init__(self, *lines: str):
        super().__init__("\n".join(lines))
        self.lines = list(lines)
