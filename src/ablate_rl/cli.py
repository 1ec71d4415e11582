"""What every command-line entry point shares: its name in its usage line (``prog_name``), and a
reader that closes the pipe ends the tool quietly.

``python -m ablate_rl.run.status runs/x | head -1`` closes stdout after one line; the next write (or
the final flush) raises ``BrokenPipeError``. An entry point wrapped in ``quiet_on_closed_pipe``
then exits with status ``CLOSED_PIPE_EXIT`` (141, 128 + SIGPIPE: what a shell reports for a Unix
tool that the closed pipe stopped, so ``set -o pipefail`` sees it the same way), with no traceback
and no "Exception ignored" line at interpreter exit.
"""

from __future__ import annotations

import functools
import os
import sys
from collections.abc import Callable
from typing import ParamSpec, TypeVar

P = ParamSpec("P")
R = TypeVar("R")

CLOSED_PIPE_EXIT = 141  # 128 + SIGPIPE (13)


def quiet_on_closed_pipe(main: Callable[P, R]) -> Callable[P, R]:
    """``main``, ending with ``SystemExit(CLOSED_PIPE_EXIT)`` and no output when stdout's reader is gone."""

    @functools.wraps(main)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> R:
        try:
            try:
                return main(*args, **kwargs)
            finally:  # what is still buffered meets the closed pipe here, not at interpreter exit
                if sys.stdout is not None:
                    sys.stdout.flush()
        except BrokenPipeError:
            # the interpreter flushes stdout once more at exit: point it at devnull so that flush is silent
            devnull = os.open(os.devnull, os.O_WRONLY)
            try:
                os.dup2(devnull, sys.stdout.fileno())
            except (OSError, ValueError):  # a stdout without a file descriptor (captured, replaced)
                pass
            os.close(devnull)
            raise SystemExit(CLOSED_PIPE_EXIT) from None

    return wrapper


def prog_name(module: str) -> str:
    """A tool's name in its usage line, as the user typed it: the console script
    (``ablate-rl-status``) or ``python -m ablate_rl.<room>.<module>``."""
    script = os.path.basename(sys.argv[0])
    return script if script.startswith("ablate-rl") else f"python -m ablate_rl.{module}"


def positive_int(text: str) -> int:
    """An argparse ``type``: an integer of at least 1 (argparse names the option in its one-line error)."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        import argparse

        raise argparse.ArgumentTypeError(f"{text!r} is not an integer >= 1")
    return value
