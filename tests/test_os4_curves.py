import pytest

from glass_guidance.geometry import Ellipse, Lame
from glass_guidance.laws import Glass
from glass_guidance.sim import simulate
from glass_guidance.vehicles.os4 import OS4


@pytest.mark.slow
@pytest.mark.parametrize("curve", [Ellipse(a=30.0, b=15.0), Lame(a=30.0, b=15.0, n=4.0)],
                         ids=["ellipse", "lame"])
def test_os4_improved_tracks_non_circular_curves(curve):
    """The cascade's radial feed-forward uses ė = ḋ − r'(γ) γ̇ (u[U_R1]); without the r' term the
    steady error on these curves was 0.15–0.34 m."""
    res = simulate(Glass(curve=curve, k=0.08), OS4(), [40.0, 0.0], t_final=140.0, tube=0.5,
                   record=False)
    m = res.metrics.iloc[0]
    assert m["status"] == "ok"
    assert m["steady_state_error_m"] < 0.02
