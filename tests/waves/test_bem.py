"""The ``bem`` wave-load source: mesh, capytaine conventions, packaged table, loads, wiring.

Tests that call the solver skip cleanly without capytaine; the packaged table and the
loads run without it.
"""

import math

import numpy as np
import pytest

from coursekeeper.apps import wave_sources
from coursekeeper.ship.hull import box_hull, naval_vessel_sections
from coursekeeper.waves import bem
from coursekeeper.waves.rao import DOFS, ForceRAO
from coursekeeper.waves.rao_file import default_force_rao, read_table_document
from coursekeeper.waves.rao_loads import rao_wave_loads
from coursekeeper.waves.sea import realise
from coursekeeper.waves.spectra import SeaState
from coursekeeper.waves.strip import strip_yaw_coefficients
from coursekeeper.waves.wave_load import WaveLoad

G = 9.81
COARSE = (20, 4, 2)


def _area_vectors(vertices, faces):
    """Area vectors and centroids of the quads split into two triangles each."""
    q = vertices[faces]  # (n, 4, 3)
    tri = np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]])
    s = 0.5 * np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    return s, tri.mean(axis=1)


def test_hull_mesh_is_closed_with_outward_normals_and_the_lofted_volume():
    """Divergence theorem: the three volume integrals agree, positive (normals out)."""
    hull = naval_vessel_sections()
    v, f = bem.hull_mesh(hull, 40, 6, 3)
    s, c = _area_vectors(v, f)
    volumes = [float(np.sum(c[:, i] * s[:, i])) for i in range(3)]
    assert volumes == pytest.approx([volumes[0]] * 3, rel=1e-9)
    fine = bem.lofted_sections(hull, 4000)
    assert volumes[0] == pytest.approx(fine.displacement, rel=2e-3)  # the loft's volume
    assert volumes[0] == pytest.approx(hull.displacement, rel=0.01)  # near the boxes' 357 m^3
    waterplane = float(np.sum(fine.breadth * fine.dx))
    # closed but for the waterplane: the area vectors sum to (0, 0, -A_wp)
    assert np.sum(s, axis=0) == pytest.approx([0, 0, -waterplane], rel=1e-3, abs=1e-9)
    assert np.all(c[:, 2] <= 1e-12)  # immersed part only
    bottom = c[:, 2] < 0.999 * c[:, 2].min()  # deepest panels
    assert np.all(s[bottom, 2] < 0)
    port = c[:, 1] > 0.49 * hull.breadth.max()
    assert np.all(s[port, 1] > 0)
    lv, lf = bem.lid_mesh(hull, 40, 6)
    ls, _ = _area_vectors(lv, lf)
    assert np.all(ls[:, 2] < 0)  # lid normals point down, into the hull
    assert np.sum(-ls[:, 2]) == pytest.approx(waterplane, rel=1e-3)


def test_capytaine_to_rao_signs_and_conjugate():
    f = dict(zip(bem.CAPYTAINE_DOFS, [1 + 2j, 1 + 2j, 1 + 2j, 1 + 2j, 1 + 2j, 1 + 2j],
                 strict=True))
    h = bem.capytaine_to_rao(f)
    assert h == pytest.approx(bem.FRAME_SIGN * (1 - 2j))
    assert list(bem.FRAME_SIGN) == [1, -1, -1, 1, -1, -1]


def _fk_yaw_volume(k, beta, sections, rho=bem.RHO, g=G):
    """Complete FK yaw moment of a box-section hull, lead convention, N m/m.

    Gauss's theorem on the closed hull (the waterplane adds no yaw moment):
    ``N = -int_V (x dp/dy - y dp/dx) dV`` with ``p = rho g exp(-k z) cos(a - k y sin b)``,
    ``a = theta0 - k x cos b`` (body frame, z down). Per box section, in closed form:
    the ``x sin b`` term is eq 14, the ``-y cos b`` term is the pressure on the
    sloping sides and end faces (``-y F_x``), which eq 14 leaves out.
    """
    k, beta = np.broadcast_arrays(np.asarray(k, float), np.asarray(beta, float))
    k, beta = k[..., None], beta[..., None]
    sb, cb = np.sin(beta), np.cos(beta)
    x, h = sections.x, 0.5 * sections.breadth
    depth = (1 - np.exp(-k * sections.draught)) / k
    q = k * sb
    int_sin = 2 * np.sin(q * h) / q  # int sin(a - q y) dy = sin(a) * this
    int_ysin = -2 * (np.sin(q * h) - q * h * np.cos(q * h)) / q**2  # = cos(a) * this
    a0 = -k * x * cb  # a at theta0 = 0; at theta0 = pi/2 sin(a) -> cos(a0), cos(a) -> -sin(a0)
    w = -rho * g * k * depth * sections.dx

    def moment(sin_a, cos_a):
        return np.sum(w * (x * sb * sin_a * int_sin - cb * cos_a * int_ysin), axis=-1)

    return moment(np.sin(a0), np.cos(a0)) - 1j * moment(np.cos(a0), -np.sin(a0))


def test_froude_krylov_part_agrees_with_strip_closed_form():
    """capytaine's FK integral, converted, equals the closed forms on the same lofted hull.

    Both closed forms are independent of capytaine: eq 14 (strip sum of the side walls),
    exact in beam seas and within 10 % in oblique seas, where it misses the ``-y F_x``
    moment of the sloping sides, and the complete volume form, within 1 % everywhere. A
    wrong heading map (``wave_direction = +beta``), a missing conjugate or a wrong frame
    sign changes the complex value by far more than the tolerances.
    """
    pytest.importorskip("capytaine")
    hull = naval_vessel_sections()
    body = bem.floating_body(hull, resolution=(40, 6, 3), lid=False)
    omega = np.array([0.5, 0.8, 1.2])
    beta = np.deg2rad([90.0, 135.0, 45.0])
    _, fk, _ = bem.solve_excitation(body, omega, beta, froude_krylov_only=True)
    fine = bem.lofted_sections(hull, 2000)
    d1, d2 = strip_yaw_coefficients(omega[:, None] ** 2 / G, beta[None, :], fine, rho=bem.RHO)
    strip = d1 - 1j * d2
    err = np.abs(fk[5] - strip) / np.abs(strip)
    assert err[:, 0].max() < 0.005  # beam seas: eq 14 is the whole FK moment
    assert 0.02 < err[:, 1:].max() < 0.10  # oblique: the -y F_x term eq 14 misses
    full = _fk_yaw_volume(omega[:, None] ** 2 / G, beta[None, :], fine)
    assert (np.abs(fk[5] - full) / np.abs(full)).max() < 0.01
    # against the stepped box table itself: the loft differs by its geometry (< 10 %)
    d1, d2 = strip_yaw_coefficients(omega[:, None] ** 2 / G, beta[None, :], hull, rho=bem.RHO)
    assert (np.abs(fk[5] - (d1 - 1j * d2)) / np.abs(d1 - 1j * d2)).max() < 0.10


def test_froude_krylov_box_barge_sway_closed_form():
    """Sway FK force on a box barge (no loft slope): the exact wall integral, to 1 %."""
    pytest.importorskip("capytaine")
    barge = box_hull(40.0, 8.0, 2.0, 8, x_centre=2.0)
    body = bem.floating_body(barge, resolution=(40, 6, 3), lid=False)
    omega, beta = 0.7, math.radians(120.0)
    _, fk, _ = bem.solve_excitation(body, [omega], [beta], froude_krylov_only=True)
    k = omega**2 / G
    kc, ks = k * math.cos(beta), k * math.sin(beta)
    # F_y = -2 rho g sin(k B sin b / 2) D int exp(i k x cos b) dx, lead convention
    depth = (1 - math.exp(-k * 2.0)) / k
    along = np.exp(1j * kc * 2.0) * 40.0 * np.sinc(kc * 20.0 / math.pi)
    expected = 2j * bem.RHO * G * math.sin(ks * 4.0) * depth * np.conj(along)
    assert abs(fk[1, 0, 0] - expected) / abs(expected) < 0.01


@pytest.mark.slow
def test_mesh_refinement_converges():
    pytest.importorskip("capytaine")
    omega, beta = [1.0], [math.radians(135.0)]
    yaw = []
    for res in ((10, 2, 1), (20, 4, 2), (40, 6, 3)):
        total, _, _ = bem.solve_excitation(bem.floating_body(resolution=res), omega, beta)
        yaw.append(total[5, 0, 0])
    d1, d2 = abs(yaw[1] - yaw[0]), abs(yaw[2] - yaw[1])
    assert d2 < d1
    assert d2 / abs(yaw[2]) < 0.02


@pytest.mark.slow
def test_packaged_table_equals_a_fresh_computation():
    """Three frequencies of the packaged table, solved again at its resolution, with lid."""
    pytest.importorskip("capytaine")
    table = bem.default_bem_table()
    idx = [6, 11, 19]  # 0.62, 0.97, 1.53 rad/s
    omega = table.freq[idx]
    total, fk, _ = bem.solve_excitation(bem.floating_body(), omega, table.heading)
    for part, fresh in (("excitation", total), ("froude_krylov", fk)):
        h = bem.default_bem_table(part).complex[..., 0][:, idx, :]
        scale = np.abs(h).max(axis=(1, 2), keepdims=True)
        assert np.abs(fresh - h).max() / scale.min() < 1e-4, part


def test_packaged_table_shape_and_conventions():
    table = bem.default_bem_table()
    assert isinstance(table, ForceRAO)
    assert table.amp.shape == (6, 41, 13, 1)
    assert np.rad2deg(table.heading) == pytest.approx(np.arange(0, 181, 15))
    assert list(table.speed) == [0.0]
    doc, _ = read_table_document(None, bem._PACKAGED, "excitation table")
    assert "body origin" in doc["reference_point"]
    assert doc["meta"]["hull_panels"] > 500 and doc["meta"]["lid_panels"] > 0
    # long waves: diffraction vanishes relative to the FK part in surge (k -> 0)
    fk = bem.default_bem_table("froude_krylov")
    assert abs(table.complex[0, 0, 3, 0]) == pytest.approx(abs(fk.complex[0, 0, 3, 0]), rel=0.1)


def test_yaw_sway_roll_vanish_in_head_and_following_seas():
    """A port-starboard symmetric hull: no lateral excitation at 0 and 180 deg."""
    table = bem.default_bem_table()
    for dof in ("sway", "roll", "yaw"):
        a = table.amp[DOFS.index(dof), :, :, 0]
        assert a[:, [0, -1]].max() < 1e-4 * a.max(), dof  # solver noise: ~3e-5
    # and it is there in beam and bow-quartering seas
    assert table.amp[5, 10, 9, 0] > 1e5


def test_bem_wave_loads_use_the_rao_machinery():
    comps = realise(SeaState(), 3)
    beta, speed = math.radians(135.0), bem.PAPER_SPEED
    loads = bem.bem_wave_loads(comps, beta, speed)
    ref = rao_wave_loads(comps, beta, speed, rao=bem.default_bem_table())
    assert set(loads) == {"sway", "roll", "yaw"}
    for k, w in loads.items():
        assert isinstance(w, WaveLoad)
        assert w.omega_e == pytest.approx(ref[k].omega_e)
        assert w.cos_amp == pytest.approx(ref[k].cos_amp)
        assert w.phase == pytest.approx(comps.phase)
    we = comps.omega - comps.omega**2 * speed * math.cos(beta) / G  # eq 13
    assert loads["yaw"].omega_e == pytest.approx(we)
    single = bem.bem_wave_load(comps, beta, speed)
    assert single.sin_amp == pytest.approx(loads["yaw"].sin_amp)
    # zero-speed BEM: the amplitudes do not depend on the speed, only omega_e does
    slow = bem.bem_wave_load(comps, beta, 0.0)
    assert slow.amplitude == pytest.approx(single.amplitude)


def test_bem_rms_at_the_paper_sea():
    """Yaw RMS at ITTC Hs 4 m, T1 8 s, 60 components, 15 kn, 135 deg (measured values).

    The strip FK moment of the stand-in hull is 0.77 MN m; the VERES table's, about the
    body origin, 1.51 MN m as loaded (its moments moved from the CG, where the evidence puts
    them), 1.79 MN m as tabulated (taken as about the origin: MSS's and the paper's reading),
    2.06 if about midships. The BEM on the stand-in hull gives 1.29 MN m: the FK part
    matches the strip source and diffraction adds 80 %, 15 % below the VERES table as loaded,
    28 % below it as tabulated (the stand-in's sections are not the real hull's); see
    docs/wave_loads.md.
    """
    data = wave_sources.source_comparison(headings_deg=[135.0], rao_headings_deg=(135.0,),
                                 frequencies=[0.5, 1.0])
    rms = {s: data["yaw_rms"][s][0] for s in data["sources"]}
    assert rms["veres"] == pytest.approx(1.51e6, rel=0.01)
    assert rms["veres_tabulated"] == pytest.approx(1.79e6, rel=0.01)
    assert rms["bem_fk"] == pytest.approx(rms["strip"], rel=0.10)
    assert 1.5 < rms["bem"] / rms["bem_fk"] < 2.0
    assert rms["bem"] == pytest.approx(1.29e6, rel=0.05)
    # the independent panel-method measurement on this stand-in hull: FK plus
    # diffraction gives 0.7 to 0.9 of the vessel's VERES yaw moment (as tabulated) at 135 deg
    assert 0.7 <= rms["bem"] / rms["veres_tabulated"] <= 0.9
    assert rms["bem"] / rms["veres"] == pytest.approx(0.85, abs=0.01)
    low, high = data["veres_band"][0]
    assert low == pytest.approx(rms["veres"]) and high == pytest.approx(2.06e6, rel=0.02)
    assert high == pytest.approx(rms["veres_midship"])


def test_source_comparison_table_and_figure(tmp_path):
    data = wave_sources.source_comparison()
    assert set(data["rao_amplitude"]) == {90.0, 135.0, 180.0}
    rms = data["yaw_rms"]["bem"]
    assert np.all(rms[[0, -1]] < 1e-4 * rms.max())  # nothing in head/following seas
    md = wave_sources.comparison_markdown(data)
    assert len(md.strip().splitlines()) == 2 + len(data["headings_deg"])
    png = wave_sources.draw(tmp_path, data)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_config_bem_source_and_4dof():
    from coursekeeper.apps.config import ConfigError, default_config, merge, validate
    from coursekeeper.apps.scenario import build_scenario

    cfg = merge(default_config(), {"sea": {"disturbance": "bem"}})
    sc = build_scenario(cfg)
    expected = bem.bem_wave_load(sc.components, sc.sea.heading, sc.vessel.speed)
    assert sc.load.cos_amp == pytest.approx(expected.cos_amp)
    validate(merge(cfg, {"simulation": {"plant": "4dof"}}))  # accepted on the truth model
    with pytest.raises(ConfigError, match="strip"):
        validate(merge(default_config(), {"sea": {"disturbance": "strip"},
                                          "simulation": {"plant": "4dof"}}))
    with pytest.raises(ConfigError, match="hydro"):
        build_scenario(merge(cfg, {"vessel": {"name": "my ship", "lpp_m": 60.0}}))


def _write_gdf(path, vertices, faces):
    lines = ["coursekeeper test hull", "1.0 9.81", "0 0", str(len(faces))]
    lines += [" ".join(f"{c:.9g}" for c in vertices[i]) for face in faces for i in face]
    path.write_text("\n".join(lines) + "\n")


@pytest.mark.slow
def test_hydro_command_writes_a_table_the_config_reads(tmp_path):
    pytest.importorskip("capytaine")
    from coursekeeper.apps.cli import main
    from coursekeeper.apps.config import default_config, merge
    from coursekeeper.apps.scenario import build_scenario

    out = tmp_path / "table.json"
    argv = ["hydro", "--out", str(out), "--omega", "0.6:1.2:3", "--headings", "0:180:5",
            "--panels", "16,3,2", "--quiet"]
    assert main(argv) == 0
    table = bem.load_bem_table(out)
    assert table.amp.shape == (6, 3, 5, 1)
    assert main(argv) == 2  # exists: refused without --overwrite
    cfg = merge(default_config(), {"sea": {"disturbance": "bem", "bem_table": str(out),
                                           "heading_deg": 135.0}})
    sc = build_scenario(cfg)
    assert sc.load.variance > 0
    # a mesh file (GDF) of the same hull, x origin shifted by 10 m in the file
    v, f = bem.hull_mesh(naval_vessel_sections(), 16, 3, 2)
    _write_gdf(tmp_path / "hull.gdf", v + [10.0, 0.0, 0.0], f)
    out2 = tmp_path / "mesh.json"
    assert main(["hydro", "--out", str(out2), "--mesh", str(tmp_path / "hull.gdf"),
                 "--x-origin", "10", "--omega", "0.6:1.2:3", "--headings", "0:180:5",
                 "--quiet"]) == 0
    same = bem.load_bem_table(out2)
    assert np.abs(same.amp[5] - table.amp[5]).max() < 0.01 * table.amp[5].max()
    assert main(["hydro", "--out", str(tmp_path / "x.json"), "--omega", "1:0:3"]) == 2


def test_packaged_files_stay_small():
    from importlib import resources

    ref = resources.files("coursekeeper") / "data" / bem._PACKAGED
    assert len(ref.read_bytes()) < 1_000_000
    assert default_force_rao().speed.size == 5  # the VERES table is untouched


def test_gym_environment_takes_the_bem_loads():
    pytest.importorskip("gymnasium")
    from coursekeeper.gym_env import CourseKeepingEnv

    for plant in ("1dof", "4dof"):
        env = CourseKeepingEnv(plant=plant, loads_source="bem", episode_s=5.0)
        env.reset(seed=4)
        yaw = env.load if plant == "1dof" else env.load["yaw"]
        comps = realise(env.sea, np.random.default_rng(4))
        assert isinstance(yaw, WaveLoad) and yaw.n_components == comps.omega.size
        obs, *_ = env.step(np.zeros(env.action_space.shape, dtype=env.action_space.dtype))
        assert np.all(np.isfinite(obs))
    with pytest.raises(ValueError, match="strip"):
        CourseKeepingEnv(plant="4dof", loads_source="strip")
