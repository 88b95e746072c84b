"""The straight-path publisher's core (path_adjuster.straight): spacing and ends."""
import pytest

from path_adjuster.straight import straight_path


def test_straight_path_spacing_and_ends():
    pts = straight_path((0, 0), (10, 0), 3.0)
    assert pts[0] == (0.0, 0.0) and pts[-1] == (10.0, 0.0)
    assert len(pts) == 5                          # ceil(10 / 3) = 4 steps of 2.5 m
    assert pts[1] == pytest.approx((2.5, 0.0))
    diag = straight_path((1, 1), (4, 5), 1.0)     # 5 m long
    assert len(diag) == 6 and diag[3] == pytest.approx((2.8, 3.4))
    with pytest.raises(ValueError, match="spacing"):
        straight_path((0, 0), (1, 0), 0.0)
