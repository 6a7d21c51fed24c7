"""Memory kernels: :class:`MemoryKernel`, the built-ins :class:`Fickian`,
:class:`Jeffreys`, :class:`PowerLaw`, the residence-time kernels :class:`MobileImmobile`,
:class:`HeavyTailed`, :class:`Tempered` (:mod:`memdiff.kernels.renewal`), the time-changed local
flux :class:`GaussianAnomalous` (:mod:`memdiff.kernels.gaussian`), and the registry (:func:`get`,
:func:`available`, :func:`register`, :func:`unregister`, entry-point group ``memdiff.kernels``)."""

from .base import ExponentialSum, MemoryKernel, RiemannLiouville
from .registry import ENTRY_POINT_GROUP, available, get, get_class, name_of, register, unregister
from .builtin import Fickian, Jeffreys, PowerLaw  # noqa: E402  (registers the built-ins)
from .renewal import HeavyTailed, MobileImmobile, Tempered  # noqa: E402  (registers them)
from .gaussian import GaussianAnomalous  # noqa: E402  (registers it)

__all__ = [
    "ENTRY_POINT_GROUP",
    "ExponentialSum",
    "Fickian",
    "GaussianAnomalous",
    "HeavyTailed",
    "Jeffreys",
    "MemoryKernel",
    "MobileImmobile",
    "PowerLaw",
    "RiemannLiouville",
    "Tempered",
    "available",
    "get",
    "get_class",
    "name_of",
    "register",
    "unregister",
]
