"""Kernel registry: built-ins, user kernels registered in code, and third-party
kernels discovered from the entry-point group ``memdiff.kernels``."""

from __future__ import annotations

import dataclasses
import inspect
import math
import numbers
from importlib.metadata import entry_points

import numpy as np

from .base import MemoryKernel

__all__ = ["register", "unregister", "get", "get_class", "available", "name_of", "parameter_names", "stored_params",
           "ENTRY_POINT_GROUP", "ALIASES"]

ENTRY_POINT_GROUP = "memdiff.kernels"
_REGISTRY: dict[str, type[MemoryKernel]] = {}
#: the paper's words for its models, where the kernel is registered under another name:
#: ``get("fractional", D_alpha=..., alpha=...)`` is the power-law kernel of Eq. (22), whose flux law
#: is the time-fractional diffusion of Eq. (25), as :func:`memdiff.fit.compare` calls it. A kernel
#: registered under one of these names comes first
ALIASES = {"fractional": "power_law"}
_entry_points_loaded = False


def register(cls=None, *, name: str | None = None, replace: bool = False):
    """Register a :class:`MemoryKernel` subclass under ``name`` (default ``cls.name``).

    Usable as ``@register`` or ``register(MyKernel, name="mine")``.
    """

    def _do(kernel_cls):
        if not (isinstance(kernel_cls, type) and issubclass(kernel_cls, MemoryKernel)):
            raise TypeError(f"only MemoryKernel subclasses can be registered, got {kernel_cls!r}")
        key = name or kernel_cls.name
        if not key:
            raise ValueError(f"kernel {kernel_cls.__name__} has no name: set the class attribute 'name' or pass name=")
        if key in _REGISTRY and _REGISTRY[key] is not kernel_cls and not replace:
            raise ValueError(f"a kernel named {key!r} is already registered ({_REGISTRY[key].__name__}); pass replace=True")
        _REGISTRY[key] = kernel_cls
        return kernel_cls

    return _do if cls is None else _do(cls)


def unregister(name: str) -> type[MemoryKernel]:
    """Remove the kernel registered as ``name`` and return its class (a ValueError naming the
    registered kernels if there is none): the undo of :func:`register`, e.g. for a test
    that registers a kernel of its own.

    >>> from memdiff.kernels import Fickian
    >>> _ = register(Fickian, name="my_fickian")
    >>> unregister("my_fickian") is Fickian, "my_fickian" in available()
    (True, False)
    """
    _load_entry_points()  # else an entry point of the same name would come back on the next look-up
    if not isinstance(name, str) or name not in _REGISTRY:
        raise ValueError(f"no kernel named {name!r} is registered; registered: {', '.join(available())}")
    return _REGISTRY.pop(name)


def _load_entry_points() -> None:
    global _entry_points_loaded
    if _entry_points_loaded:
        return
    _entry_points_loaded = True
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        if ep.name not in _REGISTRY:
            register(ep.load(), name=ep.name)


def available() -> list[str]:
    """Names of all registered kernels (built-in, registered, and from entry points)."""
    _load_entry_points()
    return sorted(_REGISTRY)


def get_class(name: str) -> type[MemoryKernel]:
    """The kernel class registered as ``name``, or the one an alias of :data:`ALIASES` names.

    >>> get_class("fractional").__name__
    'PowerLaw'
    """
    _load_entry_points()
    try:
        return _REGISTRY[name]
    except (KeyError, TypeError):
        pass
    if isinstance(name, str) and ALIASES.get(name) in _REGISTRY:
        return _REGISTRY[ALIASES[name]]
    raise ValueError(f"unknown kernel {name!r}; available: {', '.join(available())}")


def _keyword_parameters(cls) -> tuple[list, bool]:
    """``cls(...)``'s keyword parameters, and whether it also takes ``**kwargs``."""
    try:
        sig = inspect.signature(cls)
    except (TypeError, ValueError):  # pragma: no cover - a class without an introspectable __init__
        return [], True
    kinds = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    params = list(sig.parameters.values())
    return [p for p in params if p.kind in kinds], any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params)


def parameter_names(cls: type[MemoryKernel]) -> tuple[str, ...]:
    """The parameters ``cls(...)`` takes by keyword, in order (a dataclass kernel's fields)."""
    return tuple(p.name for p in _keyword_parameters(cls)[0])


def _check_params(name: str, cls: type[MemoryKernel], params: dict) -> None:
    """A missing or unknown parameter, named together with the kernel's whole parameter list."""
    accepted, takes_any = _keyword_parameters(cls)
    missing = [p.name for p in accepted if p.default is inspect.Parameter.empty and p.name not in params]
    unknown = [] if takes_any else [k for k in params if k not in {p.name for p in accepted}]
    if not missing and not unknown:
        return
    problems = [f"missing: {', '.join(missing)}"] if missing else []
    if unknown:  # Python's own words for it, as a plain call would say
        problems.append(f"unexpected keyword argument{'s' if len(unknown) > 1 else ''} {', '.join(map(repr, unknown))}")
    names = ", ".join(p.name for p in accepted) if accepted else "none"
    raise TypeError(f"kernel {name!r} needs parameters {names}; {'; '.join(problems)}")


def get(name: str, **params) -> MemoryKernel:
    """Create the kernel registered as ``name`` with ``params``.

    A missing or unknown parameter raises a ``TypeError`` that lists the kernel's
    parameters, e.g. ``"kernel 'jeffreys' needs parameters D, k, beta; missing: beta"``;
    a parameter out of range raises the kernel's own ``ValueError``.

    >>> get("jeffreys", D=1.0, k=200.0, beta=1/9)
    Jeffreys(D=1.0, k=200.0, beta=0.1111111111111111)
    """
    cls = get_class(name)
    _check_params(name, cls, params)
    try:
        return cls(**params)
    except TypeError as exc:
        raise TypeError(f"kernel {name!r}: {exc}") from None


def name_of(kernel: MemoryKernel) -> str:
    """The registry name of ``kernel``'s class (what :func:`get` needs to re-create it)."""
    _load_entry_points()
    cls = type(kernel)
    if cls.name and _REGISTRY.get(cls.name) is cls:
        return cls.name
    for key, value in _REGISTRY.items():
        if value is cls:
            return key
    raise ValueError(f"kernel {kernel!r} is not registered: register its class to save or reload it")


def stored_params(kernel: MemoryKernel, what: str) -> dict:
    """``kernel.params`` as a file stores them, each keeping its type: a ``bool`` (NumPy's too), an
    ``int`` (any integral type, NumPy's too, in ``memdiff._filecheck.STORED_INT_RANGE``, int64's) or a finite ``float``
    (``float`` and NumPy's float64). JSON writes them as ``true``/``false``, an integer and a number
    with a point or an exponent, and reading gives the same types back, so a kernel that checks its
    ``n: int`` is re-created as it was given (files written before stored every parameter as a float,
    and read back so). Anything else is refused here, at write time, naming ``what`` (the argument
    written: ``"checkpoint"``, ``"path"``), the kernel and the parameter: a ``TypeError`` for another
    type (a float32 would come back as a float64, a string not at all), a ``ValueError`` for an int out
    of range or a float that is not finite (no reader takes those). A bed law of
    :mod:`memdiff.residence` whose parameters are numbers (``_filecheck.STORED_LAWS``: not
    ``Empirical``, whose samples are data) is stored as ``{"law": "Gamma", "shape": 0.5, "mean": 0.05}``
    and read back as that law."""
    from .. import residence
    from .._filecheck import STORED_INT_RANGE, STORED_LAWS, quote

    name = name_of(kernel)
    out = {}
    for key, value in kernel.params.items():
        where = f"{what}: kernel {name!r} parameter {key!r} = {quote(value)}"
        if isinstance(value, residence.ResidenceLaw) and type(value).__name__ in STORED_LAWS:
            # a bed law of numbers (not Empirical's samples): {"law": "Gamma", "shape": 0.5, "mean": 0.05}
            law = type(value)
            if getattr(residence, law.__name__, None) is not law:
                raise TypeError(f"{where} ({law.__module__}.{law.__name__}) cannot be stored in a file: only memdiff's "
                                f"own laws {', '.join(STORED_LAWS)} can")
            fields = {f.name: getattr(value, f.name) for f in dataclasses.fields(value) if f.init}
            stored = {"law": law.__name__}
            for field_name, number in fields.items():
                number = float(number)
                if not math.isfinite(number):
                    raise ValueError(f"{where} cannot be stored in a file: its {field_name} must be finite")
                stored[field_name] = number
            out[key] = stored
        elif isinstance(value, (bool, np.bool_)):
            out[key] = bool(value)
        elif isinstance(value, numbers.Integral):
            lo, hi = STORED_INT_RANGE
            if not lo <= int(value) < hi:
                raise ValueError(f"{where} cannot be stored in a file: an int parameter must be in [-2**63, 2**63)")
            out[key] = int(value)
        elif isinstance(value, float):  # np.float64 is one; float32, Fraction, Decimal are not
            if not math.isfinite(value):
                raise ValueError(f"{where} cannot be stored in a file: a float parameter must be finite")
            out[key] = float(value)
        else:
            raise TypeError(f"{where} ({type(value).__name__}) cannot be stored in a file: memdiff files keep int, float "
                            f"and bool parameters, each read back as its type, and the bed laws {', '.join(STORED_LAWS)} "
                            "of memdiff.residence")
    return out
