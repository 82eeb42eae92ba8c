"""User trial 3, F12: ElasticPlant.derivatives (and the plant's other public inputs) refuse a string, complex,
boolean or (derivatives) non-finite x / u with a SimulationError naming it — it raised an untyped ValueError on
"abc", dropped an imaginary part with a ComplexWarning and returned NaN for a NaN input."""

import warnings

import numpy as np
import pytest

import pitom
from pitom.errors import SimulationError
from pitom.sim import ElasticPlant


@pytest.fixture(scope="module", params=["compiled", "pinocchio"])
def plant(request):
    return ElasticPlant(pitom.load_robot("planar2-vertical"), backend=request.param)


@pytest.mark.parametrize("bad, words", [
    ("abc", "must be real numbers"), ("1", "must be real numbers"), (np.zeros(2) + 1j, "must be real numbers"),
    (np.zeros(2, dtype=bool), "must be real numbers"), ([None, None], "must be real numbers"),
    (np.full(2, np.nan), "must be finite"), (np.array([0.0, np.inf]), "must be finite"),
])
def test_derivatives_refuses_a_bad_u_naming_it(plant, bad, words):
    x, _ = plant.static_equilibrium([0.3, -0.5])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no ComplexWarning on the way
        with pytest.raises(SimulationError, match=f"motor torque u {words}"):
            plant.derivatives(x, bad)


@pytest.mark.parametrize("bad, words", [
    ("abc" * 8, "must be real numbers"), (np.zeros(8) + 0j, "must be real numbers"),
    (np.full(8, np.nan), "must be finite"),
])
def test_derivatives_refuses_a_bad_x_naming_it(plant, bad, words):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(SimulationError, match=f"state x {words}"):
            plant.derivatives(bad, np.zeros(2))


def test_derivatives_still_takes_integer_lists(plant):
    # real input of any numeric dtype is still read as floats (the same ẋ as the float array)
    x, u = plant.static_equilibrium([0.0, 0.0])
    xi = np.zeros(8, dtype=int)
    assert np.array_equal(plant.derivatives(xi.tolist(), [0, 0]), plant.derivatives(xi.astype(float), np.zeros(2)))


def test_the_extra_mode_plant_refuses_a_non_finite_input_too():
    """Helper fix3's leftover: ExtraModePlant.derivatives has its own override, which took NaN without a word."""
    from pitom.sim.extramode import ExtraMode, ExtraModePlant

    r = pitom.load_robot("heavy6")
    q = np.array(r.configuration("outstretched"))
    p = ExtraModePlant(r, ExtraMode(6.0, 0.1), at=q, friction=False)
    x = np.zeros(p.state_size)
    assert np.isfinite(p.derivatives(x, np.zeros(r.dof))).all()
    u = np.zeros(r.dof)
    u[2] = np.nan
    with pytest.raises(SimulationError, match="motor torque u must be finite, got nan at index 2"):
        p.derivatives(x, u)
    x[-1] = np.inf
    with pytest.raises(SimulationError, match="state x must be finite"):
        p.derivatives(x, np.zeros(r.dof))
