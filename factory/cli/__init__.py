"""The `factory` command: dispatch to one module per verb, map errors to exit codes.

Each module `factory/cli/<verb>.py` defines `add_parser(subparsers)` (adding its
subparser with `set_defaults(func=main)`) and `main(args) -> int`; they are found with
pkgutil, so adding a verb is adding a file. This is the only place that turns exceptions
into exit codes: `InputError` 2, `FactoryError` 1, interrupt 130, anything else 1.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import pkgutil
import sys
import traceback
from collections.abc import Sequence

from factory import __version__
from factory.errors import FactoryError, InputError

logger = logging.getLogger(__name__)


class _Formatter(logging.Formatter):
    """INFO as bare lines; warnings and errors prefixed; logger names under -v."""

    def __init__(self, verbose: bool):
        super().__init__()
        self._verbose = verbose

    def format(self, record: logging.LogRecord) -> str:
        message = record.getMessage()
        if self._verbose:
            message = f"{record.levelname.lower()} {record.name}: {message}"
        elif record.levelno >= logging.WARNING:
            message = f"{record.levelname.lower()}: {message}"
        if record.exc_info:
            message += "\n" + self.formatException(record.exc_info)
        return message


class _StderrHandler(logging.StreamHandler):
    """Writes to whatever `sys.stderr` is at the time of each record."""

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value):
        pass


def _configure_logging(verbose: bool) -> None:
    root = logging.getLogger()
    for old in [h for h in root.handlers if isinstance(h, _StderrHandler)]:
        root.removeHandler(old)
    handler = _StderrHandler()
    handler.setFormatter(_Formatter(verbose))
    root.addHandler(handler)
    root.setLevel(logging.DEBUG if verbose else logging.INFO)
    # PyOpenGL announces at INFO that its optional accelerator is missing
    logging.getLogger("OpenGL").setLevel(logging.DEBUG if verbose else logging.WARNING)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="factory", description="dexfactory: a dataset factory for dexterous robot hands"
    )
    parser.add_argument("--version", action="version", version=f"dexfactory {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logs and tracebacks")
    verbs = parser.add_subparsers(dest="verb", metavar="VERB", required=True)
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda i: i.name):
        if info.name.startswith("_"):
            continue
        try:
            module = importlib.import_module(f"{__name__}.{info.name}")
            module.add_parser(verbs)
        except Exception as exc:  # one broken verb must not take the others down
            print(
                f"warning: factory {info.name} is unavailable ({type(exc).__name__}: {exc})",
                file=sys.stderr,
            )
    for sub in verbs.choices.values():
        try:
            sub.add_argument(
                "-v",
                "--verbose",
                action="store_true",
                default=argparse.SUPPRESS,
                help="debug logs and tracebacks",
            )
        except argparse.ArgumentError:
            continue
    return parser


def _default_gl_backend() -> None:
    """Pick MuJoCo's offscreen GL backend before anything imports mujoco.

    MuJoCo reads `MUJOCO_GL` once, at import; without a display its default (GLFW) cannot
    render. EGL needs a GPU driver and libEGL; OSMesa (Debian's libosmesa6, installed by
    setup.sh) renders on any CPU. A backend whose library is missing makes `import mujoco`
    itself fail, so neither is chosen without its library (then only rendering fails).
    Spawned workers inherit the choice through the environment.
    """
    if "MUJOCO_GL" in os.environ or os.environ.get("DISPLAY"):
        return
    from ctypes.util import find_library

    if os.path.exists("/dev/nvidia0") and find_library("EGL"):
        os.environ["MUJOCO_GL"] = "egl"
    elif find_library("OSMesa"):
        os.environ["MUJOCO_GL"] = "osmesa"


def main(argv: Sequence[str] | None = None) -> int:
    """Run the `factory` command line; return the exit code."""
    _default_gl_backend()
    args = _parser().parse_args(argv)
    verbose = bool(getattr(args, "verbose", False))
    _configure_logging(verbose)
    try:
        return int(args.func(args) or 0)
    except InputError as exc:
        for line in exc.lines:
            print(line, file=sys.stderr)
        return exc.exit_code
    except FactoryError as exc:
        if verbose and exc.__cause__ is not None:
            traceback.print_exception(exc.__cause__)
        print(str(exc), file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except Exception as exc:
        if verbose:
            traceback.print_exc()
        first = (str(exc).splitlines() or [""])[0]
        print(
            f"unexpected error: {type(exc).__name__}: {first} (run with -v for the traceback)",
            file=sys.stderr,
        )
        return 1
