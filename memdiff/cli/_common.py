"""What every ``memdiff`` subcommand shares: the parser's one-line errors and the exit codes of
failures (one line on stderr, never a traceback)."""

from __future__ import annotations

import argparse
import re
import shlex

#: Any negative float literal: -1, -.5, -1e-3, -2.5E+4, -inf, -nan. argparse's own pattern
#: (``^-\d+$|^-\d*\.\d+$`` up to Python 3.12) misses exponents and inf, so ``--dt -1e-3`` was read
#: as an unknown option ("expected one argument") instead of reaching memdiff's range check.
NEGATIVE_NUMBER = re.compile(r"^-(?:\d[\d_]*(?:\.[\d_]*)?|\.\d[\d_]*)(?:e[+-]?\d+)?$|^-(?:inf|infinity|nan)$",
                             re.IGNORECASE)


class Parser(argparse.ArgumentParser):
    """Bad arguments: one line on stderr, exit code 2. A negative number is always a value
    (no memdiff option looks like one), whatever its notation."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        # argparse consults this (private, but stable since Python 2.7) pattern before taking an
        # argument that starts with '-' as a value; there is no public hook for it
        self._negative_number_matcher = NEGATIVE_NUMBER

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


class Interrupted(KeyboardInterrupt):
    """Ctrl-C outside the steps, with the sentence the command line prints."""


def failure(exc: BaseException) -> tuple[int, str] | None:
    """Exit code and message for an exception the command line reports in one line, else None."""
    from ..errors import NonFiniteStateError, SolveInterrupted  # a leaf module: no numba

    if isinstance(exc, SolveInterrupted):
        tail = "" if exc.checkpoint is None else f"; continue with: memdiff solve --resume {shlex.quote(str(exc.checkpoint))}"
        return 130, f"{exc}{tail}"
    if isinstance(exc, Interrupted):
        return 130, str(exc)
    if isinstance(exc, KeyboardInterrupt):  # Ctrl-C anywhere else: one line, the shell's code for SIGINT
        return 130, "interrupted"
    if isinstance(exc, NonFiniteStateError):
        return 1, f"error: {exc}"
    if isinstance(exc, (ValueError, TypeError, ImportError, OSError)):
        return 2, f"error: {exc}"
    if isinstance(exc, ArithmeticError):  # an overflow deep in a kernel's set-up, from odd arguments: one line too
        return 2, f"error: {type(exc).__name__}: {exc}"
    if isinstance(exc, MemoryError):
        return 2, "error: not enough memory for this run (fewer cells, steps or saves?)"
    return None

