"""The preconditioner choice of the fast Newton solver: a protocol and a ``{name: class}`` table.

:func:`.newton.newton_pcg` builds ``preconditioner_class(options.preconditioner)`` by its
``for_newton`` and then calls only the members of :class:`NewtonPreconditioner`. A class
whose backend is missing (``available()`` False) gives way to the entry its ``fallback``
names: 'amg' runs 'spacetime' without pyamg (docs/solver_notes.md, "Multigrid").
"""
from __future__ import annotations

from typing import Optional, Protocol, runtime_checkable

from ..errors import CWFError
from .multilevel import AMGPreconditioner
from .preconditioners import SpaceTimePreconditioner

__all__ = ["NewtonPreconditioner", "PRECONDITIONERS", "check_preconditioner",
           "preconditioner_class"]


@runtime_checkable
class NewtonPreconditioner(Protocol):
    """What :func:`.newton.newton_pcg` asks of its preconditioner M of the (N, N) real
    space-time Hessian, N = 2·P·q (P free frames, q vertices of ``hs``)."""

    name: str                   # its key in PRECONDITIONERS (NewtonResult.preconditioner)
    fallback: Optional[str]     # the entry used when available() is False
    block_vertices: int         # vertices in the block part (NewtonResult.block_vertices)

    @classmethod
    def available(cls) -> bool:
        """Whether its backend can be imported."""

    @classmethod
    def for_newton(cls, obj, hs, active, Z, options):
        """Built for ``newton_pcg(obj, Z, hs, options, active=active)`` at Z (K, n) complex."""

    def exact_chains(self, exact_block) -> bool:
        """Whether the exact phase switches to per-vertex time chains."""

    def update(self, Z, project=True, shift=0.0) -> bool:
        """Rebuild at Z (projected, or exact + shift·I); False if that is not SPD."""

    def aslinearoperator(self):
        """M as a (N, N) scipy LinearOperator (M @ r ≈ H⁻¹ r)."""


PRECONDITIONERS = {"spacetime": SpaceTimePreconditioner, "amg": AMGPreconditioner}
"""Values of ``NewtonOptions.preconditioner`` and their classes (the first is the default)."""


def check_preconditioner(name):
    """Refuse a ``name`` that is not a key of :data:`PRECONDITIONERS` (CWFError naming them)."""
    if not (isinstance(name, str) and name in PRECONDITIONERS):
        raise CWFError(f"solver_options.preconditioner: expected one of "
                       f"{', '.join(PRECONDITIONERS)}, got {name!r}")


def preconditioner_class(name):
    """The class run for ``name``: its table entry, or the fallback chain's first available."""
    check_preconditioner(name)
    cls = PRECONDITIONERS[name]
    while not cls.available():
        cls = PRECONDITIONERS[cls.fallback]
    return cls
