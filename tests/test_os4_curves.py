import pytest

from glass_guidance.geometry import Ellipse, Lame
from glass_guidance.laws import Glass
from glass_guidance.sim import simulate
from glass_guidance.vehicles.os4 import OS4


@pytest.mark.slow
@pytest.mark.parametrize("curve", [Ellipse(a=30.0, b=15.0), Lame(a=30.0, b=15.0, n=4.0)],
                         ids=["ellipse", "lame"])
def test_os4_improved_tracks_non_circular_curves(curve):
    """The improved cascade flies a curve of varying curvature as exactly as a circle: the
    radial feed-forward uses ė = ḋ − r'(γ) γ̇ (u[U_R1]), and the attitude loops get the bank
    angle's rate and acceleration fed forward (without them the error settled at 7–17 mm)."""
    res = simulate(Glass(curve=curve, k=0.08), OS4(), [40.0, 0.0], t_final=140.0, tube=0.5,
                   record=False)
    m = res.metrics.iloc[0]
    assert m["status"] == "ok"
    assert m["steady_state_error_m"] < 1e-4
    assert m["altitude_error_m"] < 1e-4


@pytest.mark.slow
def test_turned_over_vehicle_is_not_ok():
    """Paper cascade with real rotor limits on a heavier vehicle flips over: reported, not ok."""
    from glass_guidance.geometry import Circle

    veh = OS4(mode="paper", rotor_limits="saturated", mass=0.35)
    res = simulate(Glass(curve=Circle(radius=20.0), k=0.08), veh, [40.0, 0.0], t_final=60.0,
                   tube=0.5)
    m = res.metrics.iloc[0]
    assert m["status"] == "lost-control"
    assert m["end_time_s"] < 60.0
    assert m["peak_tilt_deg"] < 90.0 + 1e-9  # stopped as it turned over
    res = simulate(Glass(curve=Circle(radius=20.0), k=0.08), OS4(), [40.0, 0.0], t_final=20.0,
                   tube=0.5)
    assert res.metrics["status"].iloc[0] == "ok"
