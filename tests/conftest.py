import os

import pytest

os.environ.setdefault("MPLBACKEND", "agg")  # also set by the checkout's conftest.py, for the doctests of memdiff/


@pytest.fixture(autouse=True)
def _registries_restored():
    """The kernel, scheme and rule registries as they were before each test, after it: what a
    test (or a docs example run by test_docs) registered is unregistered and what it replaced is
    put back, so that no test sees another's and test order does not matter, under xdist or not."""
    from memdiff import kernels, quadrature, schemes

    kernels_before = {name: kernels.get_class(name) for name in kernels.available()}
    rules_before = {name: quadrature.get(name) for name in quadrature.available()}
    schemes_before = {name: schemes.get(name) for name in schemes.available()}
    yield
    for name in kernels.available():
        if name not in kernels_before:
            kernels.unregister(name)
    for name, cls in kernels_before.items():
        if name not in kernels.available() or kernels.get_class(name) is not cls:
            kernels.register(cls, name=name, replace=True)
    for name in quadrature.available():
        if name not in rules_before:
            quadrature.unregister(name)
    for name, cls in rules_before.items():
        if name not in quadrature.available() or quadrature.get(name) is not cls:
            quadrature.register(cls, replace=True)
    for name in schemes.available():
        if name not in schemes_before or schemes.get(name) is not schemes_before[name]:
            schemes.unregister(name)  # one registered (or a built-in replaced) with schemes.register
    for name, cls in schemes_before.items():
        if name not in schemes.available() or schemes.get(name) is not cls:
            schemes.register(cls, replace=True)
    assert set(schemes.available()) == set(schemes_before), "the scheme registry could not be restored"


def pytest_configure(config):
    """Compile (or load) every numba loop once in the controlling process before xdist
    starts its workers, so that workers load the on-disk cache instead of compiling the
    same functions at the same time and racing to write it."""
    if hasattr(config, "workerinput") or os.environ.get("NUMBA_DISABLE_JIT") == "1":
        return
    import numpy as np

    import memdiff
    from memdiff import TimeGrid, kernels

    grid = memdiff.Grid(8)
    c0 = np.cos(np.pi * grid.z) + 1
    src = lambda t, z: 0 * t * z
    for kern, kw in [
        (kernels.Jeffreys(1.0, 10.0, 0.1), dict(source=src)),
        (kernels.PowerLaw(1.0, 0.5), dict(scheme="gl")),
        (kernels.PowerLaw(1.0, 0.5), dict(scheme="l1", source=src)),
        (kernels.PowerLaw(1.0, 0.5), dict(scheme="soe")),
        (kernels.Jeffreys(1.0, 10.0, 0.1), dict(scheme="product")),
    ]:
        memdiff.solve(kern, grid, c0, t_final=0.01, dt=0.002, **kw)
    memdiff.solve(kernels.PowerLaw(1.0, 0.5), grid, c0, time_grid=TimeGrid.graded(0.01, 5, 2.0), scheme="l1")
    memdiff.solve_two_species(grid, c0, c0, D=1.0, k=1.0, beta=1.0, t_final=0.01, dt=0.002)
    memdiff._numba.reciprocal_series(np.ones(3))
    memdiff._numba.exponential_phi(np.array([0.5]), 1.0)
    from memdiff import particles

    particles.two_state(2, D=1.0, k=1.0, beta=1.0, t=[0.0, 0.1], seed=0)
    particles.ctrw(2, alpha=0.5, D_alpha=1.0, t=[0.0, 0.1], seed=0, tau=0.01)
