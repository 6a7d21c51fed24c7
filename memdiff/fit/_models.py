"""Which kernel a model name means, its parameters and their bounds, and the change of
variables the optimiser works in."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .. import kernels
from ..kernels import MemoryKernel
from ..kernels.registry import ALIASES as KERNEL_ALIASES
from ..params import TumblerParameters

#: the three models of the paper, by the names the fitting functions accept
MODELS = ("fickian", "jeffreys", "fractional")
#: the default candidates when MSD and alpha2 are fitted together: the paper's three and Gaussian
#: anomalous spreading (MSD ∝ t^alpha with alpha2 = 0: scaled or fractional Brownian motion), which
#: the MSD alone cannot tell from fractional diffusion
CANDIDATES = MODELS + ("gaussian_anomalous",)
#: model names the fits accept beside the registry's: its aliases (``fractional``) and the grain models
#: whose densities the kernels describe
ALIASES = {**KERNEL_ALIASES, "brownian": "fickian", "two_state": "jeffreys", "ctrw": "power_law",
           "sbm": "gaussian_anomalous", "fbm": "gaussian_anomalous"}


@dataclass(frozen=True)
class Model:
    """A kernel class seen as a parametric model: names, bounds, and p0 if one was given."""

    name: str
    cls: type
    names: tuple[str, ...]
    bounds: tuple[tuple[float, float], ...]
    p0: dict | None
    #: parameters that are not numbers (a MobileImmobile kernel's bed law), held at the values of
    #: the instance the model was made from
    constants: dict = dataclasses.field(default_factory=dict)

    def kernel(self, values) -> MemoryKernel:
        return self.cls(**self.constants, **dict(zip(self.names, values)))


def resolve(model, p0=None) -> Model:
    """``model``: a name in :data:`MODELS`, a registered kernel name, a kernel class, or a
    kernel instance (whose parameters become the starting point)."""
    instance = None
    if isinstance(model, MemoryKernel):
        instance, cls = model, type(model)
        name = cls.name or cls.__name__
    elif isinstance(model, type) and issubclass(model, MemoryKernel):
        cls, name = model, model.name or model.__name__
    elif isinstance(model, str):
        key = ALIASES.get(model, model)
        if key not in kernels.available():
            raise ValueError(f"model must be one of {', '.join(MODELS)} or a registered kernel "
                             f"({', '.join(kernels.available())}), got {model!r}")
        cls, name = kernels.get_class(key), model
    else:
        raise TypeError(f"model must be a model name, a MemoryKernel class or instance, got {model!r}")
    if not dataclasses.is_dataclass(cls) or not [f for f in dataclasses.fields(cls) if f.init]:
        raise ValueError(f"model {name!r} declares no parameters: a fitted kernel must be a dataclass "
                         "whose fields are its parameters")
    fields = [f for f in dataclasses.fields(cls) if f.init]
    names = tuple(f.name for f in fields if _numeric(f))
    others = [f.name for f in fields if not _numeric(f)]
    if others and instance is None:
        raise ValueError(f"model {name!r} has parameters that are not numbers ({', '.join(others)}): pass an "
                         f"instance (e.g. {cls.__name__}(...)), whose {', '.join(others)} stay fixed while "
                         f"{', '.join(names)} are fitted")
    constants = {n: getattr(instance, n) for n in others}
    declared = getattr(cls, "parameter_bounds", {}) or {}
    bounds = tuple(tuple(map(float, declared.get(n, (-math.inf, math.inf)))) for n in names)
    start = None
    if instance is not None:
        start = {n: float(getattr(instance, n)) for n in names}
    if p0 is not None:
        start = {**(start or {}), **_start_from(p0, names, name)}
    return Model(name=name, cls=cls, names=names, bounds=bounds, p0=start, constants=constants)


def _numeric(field) -> bool:
    """Whether a kernel's dataclass field is a number (fitted) rather than an object (held fixed)."""
    return field.type in (float, int, "float", "int")


def _start_from(p0, names, model_name) -> dict:
    if isinstance(p0, TumblerParameters):
        table = {"D": p0.D, "k": p0.k, "beta": p0.beta}
        if names == ("D",):
            table = {"D": p0.D_effective}
        missing = [n for n in names if n not in table]
        if missing:
            raise ValueError(f"p0: a TumblerParameters gives D, k and beta; model {model_name!r} needs {missing}")
        return {n: table[n] for n in names}
    if isinstance(p0, dict):
        unknown = sorted(set(p0) - set(names))
        if unknown:
            raise ValueError(f"p0 has unknown parameters {unknown}; model {model_name!r} has {list(names)}")
        return {k: float(v) for k, v in p0.items()}
    values = np.atleast_1d(np.asarray(p0, dtype=float))
    if values.shape != (len(names),):
        raise ValueError(f"p0 must have {len(names)} values {list(names)} for model {model_name!r}, got {p0!r}")
    return dict(zip(names, values.tolist()))


# --- change of variables: the optimiser sees unbounded u, the model sees theta ---------

def to_internal(theta, bound):
    lo, hi = bound
    if math.isinf(lo) and math.isinf(hi):
        return theta
    if math.isinf(hi):
        return math.log(theta - lo)
    if math.isinf(lo):
        return -math.log(hi - theta)
    f = (theta - lo) / (hi - lo)
    return math.log(f / (1.0 - f))


#: |log| of a parameter beyond which the optimiser is stopped (1e100 away from its bound)
_U_MAX = 230.0


def to_natural(u, bound):
    """``theta(u)`` and ``d theta / d u``."""
    lo, hi = bound
    if math.isinf(lo) and math.isinf(hi):
        return u, 1.0
    if math.isinf(hi):
        e = math.exp(min(max(u, -_U_MAX), _U_MAX))
        return lo + e, e
    if math.isinf(lo):
        e = math.exp(min(max(-u, -_U_MAX), _U_MAX))
        return hi - e, e
    s = 0.5 * (1.0 + math.tanh(0.5 * u))  # logistic, overflow-free
    return lo + (hi - lo) * s, (hi - lo) * s * (1.0 - s)


def check_start(model: Model, start: dict) -> None:
    for n, b in zip(model.names, model.bounds):
        if n in start:
            v = start[n]
            if not (math.isfinite(v) and b[0] < v < b[1]):
                raise ValueError(f"{n} = {v!r} is outside the model's range ({b[0]:g}, {b[1]:g}) for {model.name!r}")
