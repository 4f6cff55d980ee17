"""Section tables: validation, geometry, the parametric stand-in and CSV input/output."""

import math

import numpy as np
import pytest

from coursekeeper.ship.hull import (
    NAVAL_VESSEL_LCG_FROM_AP,
    NAVAL_VESSEL_X_ORIGIN_FROM_AP,
    HullSections,
    box_hull,
    load_sections_csv,
    naval_vessel_sections,
    parametric_hull,
    parametric_hull_parameters,
    save_sections_csv,
)


def test_origin_is_lcg_minus_xg():
    assert NAVAL_VESSEL_X_ORIGIN_FROM_AP == pytest.approx(20.41 + 3.38, abs=1e-12)


def test_box_geometry():
    h = box_hull(50.0, 8.0, 2.5, 25, x_centre=-1.0)
    np.testing.assert_allclose(h.dx, 2.0)
    assert h.length == pytest.approx(50.0)
    assert h.displacement == pytest.approx(50.0 * 8.0 * 2.5)
    assert h.lcb == pytest.approx(-1.0, abs=1e-12)
    assert h.edges[0] == pytest.approx(-26.0) and h.edges[-1] == pytest.approx(24.0)


def test_general_table_uses_midpoints():
    h = HullSections([0.0, 1.0, 3.0, 7.0], [1.0, 2.0, 2.0, 1.0], [1.0, 1.0, 1.0, 1.0])
    np.testing.assert_allclose(h.edges, [-0.5, 0.5, 2.0, 5.0, 9.0])
    np.testing.assert_allclose(h.dx, [1.0, 1.5, 3.0, 4.0])
    assert h.length == pytest.approx(9.5)
    assert h.displacement == pytest.approx(1.0 + 3.0 + 6.0 + 4.0)


def test_refined_keeps_geometry():
    h = parametric_hull(n_sections=10)
    r = h.refined(4)
    assert r.n_sections == 40
    assert r.displacement == pytest.approx(h.displacement, rel=1e-13)
    assert r.length == pytest.approx(h.length, rel=1e-13)
    np.testing.assert_allclose(r.edges[::4], h.edges, atol=1e-12)


@pytest.mark.parametrize("n", [3, 7, 20, 21, 60])
def test_parametric_hull_matches_main_dimensions(n):
    h = parametric_hull(n_sections=n)
    assert h.n_sections == n
    assert h.length == pytest.approx(51.5, rel=1e-6)
    assert h.breadth.max() == pytest.approx(8.6, rel=1e-6)
    assert h.draught.max() == pytest.approx(2.3, rel=1e-6)
    assert h.displacement == pytest.approx(357.0, rel=1e-6)
    # Body frame: the AP lies 23.79 m aft of the origin, the FP 27.71 m ahead.
    assert h.edges[0] == pytest.approx(-23.79, abs=1e-9)
    assert h.edges[-1] == pytest.approx(51.5 - 23.79, abs=1e-9)
    # Affine sections, fine ends, symmetric about midship: LCB at Lpp / 2 from the AP.
    np.testing.assert_allclose(h.breadth / h.draught, 8.6 / 2.3, rtol=1e-12)
    np.testing.assert_allclose(h.breadth, h.breadth[::-1], rtol=1e-9)
    assert h.lcb == pytest.approx(51.5 / 2 - 23.79, abs=1e-9)
    assert np.all(np.diff(h.breadth[: n // 2]) > 0)


def test_parametric_hull_shape_parameter():
    p, q = parametric_hull_parameters()
    assert q == 1.0
    # A smooth sin^p family: Cb = 357 / (51.5 * 8.6 * 2.3) = 0.3505 needs p ~ 2.4.
    assert 2.0 < p < 3.0
    # Continuous check: int_0^1 sin(pi xi)^(2p) d xi = Gamma(p + 1/2) / (sqrt(pi) Gamma(p + 1)).
    cb = math.gamma(p + 0.5) / (math.sqrt(math.pi) * math.gamma(p + 1.0))
    assert cb == pytest.approx(357.0 / (51.5 * 8.6 * 2.3), rel=2e-2)
    # Fuller displacement -> smaller exponent.
    assert parametric_hull_parameters(displacement=600.0)[0] < p


def test_parametric_hull_lcb_option():
    h = parametric_hull(lcb_from_ap=20.41)
    assert h.lcb == pytest.approx(20.41 - 23.79, abs=1e-7)
    assert h.displacement == pytest.approx(357.0, rel=1e-9)
    assert h.breadth.max() == pytest.approx(8.6) and h.draught.max() == pytest.approx(2.3)
    with pytest.raises(ValueError, match="lcb_from_ap"):
        parametric_hull(lcb_from_ap=1.0)


def test_parametric_hull_impossible_displacement():
    with pytest.raises(ValueError, match="displacement"):
        parametric_hull(displacement=51.5 * 8.6 * 2.3 * 1.01)
    with pytest.raises(ValueError, match="displacement"):
        parametric_hull(displacement=1.0)
    with pytest.raises(ValueError, match="displacement"):
        parametric_hull(displacement=-5.0)
    with pytest.raises(ValueError, match="largest section alone"):
        parametric_hull(n_sections=2)  # both sections are the largest: a box only
    box = parametric_hull(displacement=51.5 * 8.6 * 2.3)
    np.testing.assert_allclose(box.breadth, 8.6)


@pytest.mark.parametrize("kwargs, field", [
    ({"x": [0.0, 1.0, 1.0]}, "x"),
    ({"x": [0.0, 2.0, 1.0]}, "x"),
    ({"x": [0.0, float("nan"), 2.0]}, "x"),
    ({"breadth": [1.0, -1.0, 1.0]}, "breadth"),
    ({"draught": [1.0, 1.0, -0.1]}, "draught"),
    ({"draught": [1.0, 1.0]}, "length"),
    ({"x": [[0.0, 1.0, 2.0]]}, "x"),
])
def test_hull_validation_names_the_field(kwargs, field):
    base = {"x": [0.0, 1.0, 2.0], "breadth": [1.0, 2.0, 1.0], "draught": [1.0, 1.0, 1.0]}
    base.update(kwargs)
    with pytest.raises(ValueError, match=field):
        HullSections(**base)
    with pytest.raises(ValueError, match="at least 2"):
        HullSections([0.0], [1.0], [1.0])


def test_csv_round_trip(tmp_path):
    h = parametric_hull(n_sections=13, lcb_from_ap=22.0)
    path = tmp_path / "hull.csv"
    save_sections_csv(h, path, x_origin_from_ap=10.0, comment="test table\nsecond line")
    text = path.read_text()
    assert text.startswith("# test table\n# second line\nx,breadth,draught\n")
    back = load_sections_csv(path, x_origin_from_ap=10.0)
    np.testing.assert_allclose(back.x, h.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(back.breadth, h.breadth, rtol=1e-14)
    np.testing.assert_allclose(back.draught, h.draught, rtol=1e-14)
    assert back.name == "hull.csv"
    # A different origin shifts the body frame, nothing else.
    shifted = load_sections_csv(path, x_origin_from_ap=12.5)
    np.testing.assert_allclose(shifted.x, h.x - 2.5, atol=1e-12)


def test_csv_column_order_and_comments(tmp_path):
    path = tmp_path / "hull.csv"
    path.write_text("# comment\n\ndraught, x ,breadth\n1.0,0.0,2.0\n1.5,1.0,3.0\n")
    h = load_sections_csv(path, x_origin_from_ap=0.5)
    np.testing.assert_allclose(h.x, [-0.5, 0.5])
    np.testing.assert_allclose(h.breadth, [2.0, 3.0])
    np.testing.assert_allclose(h.draught, [1.0, 1.5])


@pytest.mark.parametrize("body, match", [
    ("x,breadth\n0,1\n1,1\n", r"line 1.*header"),
    ("x,breadth,draught\n0,1,1\n1,abc,1\n", r"line 3, column 'breadth'.*'abc'"),
    ("x,breadth,draught\n0,1,1\n1,1\n", r"line 3.*expected 3 fields, got 2"),
    ("x,breadth,draught\n0,1,1\n1,1,-2\n", r"line 3, column 'draught'.*>= 0"),
    ("x,breadth,draught\n0,1,1\n0,1,1\n", r"line 3, column 'x'.*increase"),
    ("x,breadth,draught\n0,1,1\n1,nan,1\n", r"line 3, column 'breadth'.*finite"),
    ("x,breadth,draught\n0,1,1\n", r"at least 2 sections"),
    ("# only a comment\n", r"no header"),
])
def test_malformed_csv_names_file_line_column(tmp_path, body, match):
    path = tmp_path / "bad.csv"
    path.write_text(body)
    with pytest.raises(ValueError, match=match) as err:
        load_sections_csv(path)
    assert "bad.csv" in str(err.value)


def test_packaged_example_is_the_parametric_hull():
    h = naval_vessel_sections()
    ref = parametric_hull(lcb_from_ap=NAVAL_VESSEL_LCG_FROM_AP)  # floats level: LCB = LCG
    np.testing.assert_allclose(h.x, ref.x, atol=1e-12)
    np.testing.assert_allclose(h.breadth, ref.breadth, rtol=1e-13)
    np.testing.assert_allclose(h.draught, ref.draught, rtol=1e-13)
    assert h.displacement == pytest.approx(357.0, rel=1e-9)
    lcb_from_ap = h.lcb + NAVAL_VESSEL_X_ORIGIN_FROM_AP
    assert lcb_from_ap == pytest.approx(NAVAL_VESSEL_LCG_FROM_AP, abs=1e-6)


def test_stand_in_hull_is_the_packaged_table_for_the_naval_vessel_at_any_speed():
    from coursekeeper.ship.hull import naval_vessel_sections, stand_in_hull
    from coursekeeper.ship.vessel import NAVAL_VESSEL, Vessel

    for vessel in (NAVAL_VESSEL, NAVAL_VESSEL.with_speed(4.0)):
        hull = stand_in_hull(vessel)
        assert hull.name == naval_vessel_sections().name
        np.testing.assert_array_equal(hull.breadth, naval_vessel_sections().breadth)
    other = stand_in_hull(Vessel(lpp=40.0, beam=7.0, draught=2.0, displacement=200.0,
                                 lcg=18.0, xg=-1.0))
    assert other.name.endswith("parametric")
    volume = np.trapezoid(other.breadth * other.draught, other.x)
    assert volume == pytest.approx(200.0, rel=2e-2)  # its own displacement
