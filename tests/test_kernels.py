"""Kernels and their registry, including discovery through entry points."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import textwrap
from dataclasses import dataclass

import numpy as np
import pytest
from scipy.integrate import quad

from memdiff import kernels
from memdiff.kernels import MemoryKernel


def test_builtins_are_registered():
    assert {"fickian", "jeffreys", "power_law"} <= set(kernels.available())
    k = kernels.get("jeffreys", D=2.0, k=10.0, beta=0.25)
    assert isinstance(k, kernels.Jeffreys) and k.params == {"D": 2.0, "k": 10.0, "beta": 0.25}
    assert repr(k) == "Jeffreys(D=2.0, k=10.0, beta=0.25)"


def test_unknown_kernel_lists_available():
    with pytest.raises(ValueError, match=r"^unknown kernel 'maxwell'; available: .*fickian.*jeffreys.*power_law"):
        kernels.get("maxwell")
    with pytest.raises(TypeError, match="^kernel 'fickian'"):
        kernels.get("fickian", D=1.0, k=2.0)


def test_the_papers_word_fractional_names_the_power_law_kernel():
    """``fractional`` (as the fits call the model of Eq. (25)) is the power-law kernel; it is an
    alias, not a second registration, and a kernel registered under that name comes first."""
    k = kernels.get("fractional", D_alpha=2.0, alpha=0.5)
    assert k == kernels.PowerLaw(D_alpha=2.0, alpha=0.5) and kernels.name_of(k) == "power_law"
    assert "fractional" not in kernels.available()
    with pytest.raises(TypeError, match="^kernel 'fractional' needs parameters D_alpha, alpha"):
        kernels.get("fractional", D=1.0)

    kernels.register(kernels.Fickian, name="fractional")
    try:
        assert kernels.get_class("fractional") is kernels.Fickian
    finally:
        kernels.unregister("fractional")
    assert kernels.get_class("fractional") is kernels.PowerLaw


def test_jeffreys_kernel_is_eq_mem_kernel():
    k = kernels.Jeffreys(D=1.5, k=4.0, beta=0.5)
    t = np.array([0.01, 0.3, 2.0])
    np.testing.assert_allclose(k(t), -1.5 * 4.0 * np.exp(-4.0 * 1.5 * t), rtol=1e-15)
    es = k.exponential_sum()
    np.testing.assert_allclose(es(t), k(t), rtol=1e-15)
    assert k.local_diffusivity == 1.5 and k.D_F == pytest.approx(0.5)
    # the memory takes away exactly D - D_F of the local diffusivity: int_0^inf K_reg = -(D - D_F)
    assert quad(lambda s: float(k(s)), 0, np.inf)[0] == pytest.approx(-(1.5 - k.D_F), rel=1e-10)


def test_power_law_kernel_is_eq_plaw_kernel():
    k = kernels.PowerLaw(D_alpha=0.8, alpha=2 / 3)
    t = np.array([0.1, 1.0, 5.0])
    np.testing.assert_allclose(k(t), -0.8 * (1 / 3) / math.gamma(2 / 3) * t ** (2 / 3 - 2), rtol=1e-14)
    assert k.riemann_liouville.alpha == 2 / 3 and not k.integrable
    assert k.exponential_sum() is None


@pytest.mark.parametrize(
    "factory,name",
    [
        (lambda: kernels.Fickian(0.0), "D"),
        (lambda: kernels.Jeffreys(1.0, -2.0, 0.1), "k"),
        (lambda: kernels.Jeffreys(1.0, 2.0, np.inf), "beta"),
        (lambda: kernels.PowerLaw(-1.0, 0.5), "D_alpha"),
    ],
)
def test_bad_parameters(factory, name):
    with pytest.raises(ValueError, match=f"^{name} must"):
        factory()


def test_register_user_kernel():
    @dataclass(frozen=True, repr=False)
    class Stretched(MemoryKernel):
        name = "test_stretched"
        D: float = 1.0

        @property
        def local_diffusivity(self):
            return self.D

        def regular(self, t):
            return -np.exp(-np.sqrt(np.asarray(t, dtype=float)))

    kernels.register(Stretched)
    assert "test_stretched" in kernels.available()
    assert isinstance(kernels.get("test_stretched", D=2.0), Stretched)
    with pytest.raises(ValueError, match="already registered"):
        kernels.register(type("Other", (Stretched,), {"name": "test_stretched"}))
    with pytest.raises(TypeError, match="only MemoryKernel subclasses"):
        kernels.register(dict)
    assert kernels.unregister("test_stretched") is Stretched and "test_stretched" not in kernels.available()
    with pytest.raises(ValueError, match=r"^no kernel named 'test_stretched' is registered; registered: .*\bfickian\b"):
        kernels.unregister("test_stretched")


def test_entry_point_discovery(tmp_path):
    """A third-party package that declares an entry point in group memdiff.kernels
    appears in available() and solves, with no change to memdiff."""
    (tmp_path / "tumbler_plugin.py").write_text(textwrap.dedent('''
        from dataclasses import dataclass
        import numpy as np
        from memdiff.kernels import MemoryKernel, ExponentialSum

        @dataclass(frozen=True, repr=False)
        class Maxwell(MemoryKernel):
            D: float
            tau: float

            @property
            def local_diffusivity(self):
                return self.D

            def regular(self, t):
                return -self.D / self.tau * np.exp(-np.asarray(t) / self.tau) * 0.5

            def exponential_sum(self):
                return ExponentialSum(np.array([-0.5 * self.D / self.tau]), np.array([1 / self.tau]))
    '''))
    dist = tmp_path / "tumbler_plugin-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: tumbler-plugin\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[memdiff.kernels]\nmaxwell = tumbler_plugin:Maxwell\n")
    code = textwrap.dedent('''
        import numpy as np, memdiff
        from memdiff import kernels
        assert "maxwell" in kernels.available(), kernels.available()
        k = kernels.get("maxwell", D=1.0, tau=0.1)
        g = memdiff.Grid(20)
        s = memdiff.solve(k, g, np.cos(np.pi * g.z) + 1, t_final=0.1, dt=0.01)
        print(s.scheme, round(float(s.mass()[-1]), 12))
    ''')
    env = dict(os.environ, PYTHONPATH=str(tmp_path) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["exponential", "2.0"]


def test_get_names_the_parameters_when_one_is_missing_or_unknown():
    """The registry checks the names before the class sees them (it used to say
    ``__init__() missing 1 required positional argument: 'beta'``)."""
    with pytest.raises(TypeError, match=r"^kernel 'jeffreys' needs parameters D, k, beta; missing: beta$"):
        kernels.get("jeffreys", D=1.0, k=200.0)
    with pytest.raises(TypeError, match=r"^kernel 'power_law' needs parameters D_alpha, alpha; missing: D_alpha, alpha$"):
        kernels.get("power_law")
    with pytest.raises(TypeError, match=r"^kernel 'fickian' needs parameters D; unexpected keyword argument 'k'$"):
        kernels.get("fickian", D=1.0, k=2.0)
    both = r"^kernel 'jeffreys' needs parameters D, k, beta; missing: beta; unexpected keyword argument 'bta'$"
    with pytest.raises(TypeError, match=both):
        kernels.get("jeffreys", D=1.0, k=200.0, bta=0.1)
    with pytest.raises(TypeError, match=r"^kernel 'fickian' needs parameters D; unexpected keyword arguments 'k', 'x'$"):
        kernels.get("fickian", D=1.0, k=2.0, x=3.0)
    with pytest.raises(ValueError, match=r"^alpha must be a finite number in \(0, 1\), got 2"):  # a range: the kernel's own
        kernels.get("power_law", D_alpha=1.0, alpha=2.0)
    assert kernels.registry.parameter_names(kernels.Jeffreys) == ("D", "k", "beta")


def test_get_respects_defaults_and_var_keywords():
    @dataclass(frozen=True, repr=False)
    class WithDefault(MemoryKernel):
        D: float
        tau: float = 1.0

        def regular(self, t):
            return np.zeros_like(np.asarray(t, dtype=float))

    class AnyParams(MemoryKernel):
        def __init__(self, **params):
            self.given = params

        def regular(self, t):
            return np.zeros_like(np.asarray(t, dtype=float))

    kernels.register(WithDefault, name="test_with_default", replace=True)
    kernels.register(AnyParams, name="test_any_params", replace=True)
    assert kernels.get("test_with_default", D=2.0).tau == 1.0
    with pytest.raises(TypeError, match=r"^kernel 'test_with_default' needs parameters D, tau; missing: D$"):
        kernels.get("test_with_default", tau=2.0)
    assert kernels.get("test_any_params", x=1.0).given == {"x": 1.0}
