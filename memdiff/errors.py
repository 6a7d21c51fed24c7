"""The exceptions memdiff raises besides ``ValueError``/``TypeError`` for bad arguments.

:class:`NonFiniteStateError` and :class:`SolveInterrupted` come from a solve
(:func:`memdiff.solve`, :func:`memdiff.resume`); both carry what was computed before.
:class:`Interrupted` is how the time loop tells its caller that Ctrl-C arrived; the
integrator turns it into :class:`SolveInterrupted` after writing the final checkpoint.
"""

from __future__ import annotations

__all__ = ["Interrupted", "NonFiniteStateError", "SolveInterrupted"]


class NonFiniteStateError(FloatingPointError):
    """The state became non-finite; ``step`` and ``t`` say where.

    ``last_good`` is a :class:`~memdiff.Solution` holding every snapshot saved before the
    failure and, as its last row, the state after step ``step - 1`` (the last finite
    one), recomputed deterministically; None when it could not be rebuilt (a resumed run
    whose checkpoint is gone).
    """

    def __init__(self, step: int, t: float, last_good=None):
        super().__init__(f"the solution became non-finite at step {step} (t = {t:.6g})")
        self.step = step
        self.t = t
        self.last_good = last_good


class SolveInterrupted(KeyboardInterrupt):
    """Ctrl-C (SIGINT) stopped a solve at a step boundary, cleanly.

    ``step`` and ``t`` are where it stopped, ``partial`` a :class:`~memdiff.Solution` with
    the snapshots saved so far and the state at ``step`` as its last row, ``checkpoint``
    the file written on the way out (None if the run had none). It is a
    ``KeyboardInterrupt``, so code that does not catch it stops as usual; the checkpoint
    continues with :func:`memdiff.resume` exactly as an uninterrupted run would.
    """

    def __init__(self, step: int, t: float, partial=None, checkpoint=None):
        where = f"interrupted at step {step} (t = {t:.6g})"
        if checkpoint is not None:
            where += f"; checkpoint written to {str(checkpoint)!r}"
        super().__init__(where)
        self.step = step
        self.t = t
        self.partial = partial
        self.checkpoint = checkpoint


class Interrupted(Exception):
    """Ctrl-C arrived and the time loop stopped after step ``n`` with ``snapshots`` saved.

    Raised by :func:`memdiff.integrator.run` for its caller to finish up (the integrator
    turns it into :class:`SolveInterrupted`); not an error a user sees."""

    def __init__(self, n: int, snapshots: list):
        super().__init__(f"interrupted after step {n}")
        self.n = n
        self.snapshots = snapshots
