"""Recording readers: cross-library C3D round trip, Nexus CSV, long CSV, malformed files, rig/1."""
import json
import math

import numpy as np
import pytest

from solvers.kinematics.recording import (Recording, read_c3d, read_long_csv, read_nexus_csv, read_recording,
                                          write_c3d, write_long_csv, write_nexus_csv)
from solvers.kinematics.rig import parse_rig, read_rig, spar_marker_distance

LABELS = ("WR", "S060", "S080", "S500")


def _rec(n=40, seed=0, dropouts=True):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 400.0
    p = rng.uniform(-0.5, 0.5, (n, len(LABELS), 3))
    if dropouts:
        p[5, 1] = np.nan
        p[6:9, 3] = np.nan
    return Recording(t, LABELS, p)


def test_c3d_written_by_c3d_library_read_by_ezc3d(tmp_path):
    """Write with the `c3d` package (metres and mm), read with our ezc3d reader: 1e-6 m round trip."""
    c3d = pytest.importorskip("c3d")
    rec = _rec()
    for units, scale in (("m", 1.0), ("mm", 1e3)):
        w = c3d.Writer(point_rate=400.0, point_units=f"{units:<4}")
        for i in range(rec.n_frames):
            pts = np.zeros((len(LABELS), 5), np.float32)
            xyz = rec.positions_m[i] * scale
            miss = np.isnan(xyz).any(1)
            pts[:, :3] = np.where(np.isnan(xyz), 0.0, xyz)
            pts[miss, 3] = -1.0
            w.add_frames([(pts, np.zeros((0, 0)))])
        w.set_point_labels(list(LABELS))
        path = tmp_path / f"c3dlib_{units}.c3d"
        with open(path, "wb") as fh:
            w.write(fh)
        got = read_c3d(path)
        assert got.labels == LABELS
        assert got.sample_rate_hz == pytest.approx(400.0)
        np.testing.assert_array_equal(np.isnan(got.positions_m), np.isnan(rec.positions_m))
        err = np.nanmax(np.abs(got.positions_m - rec.positions_m))
        assert err < 1e-6, (units, err)


def test_c3d_written_by_ezc3d_read_by_c3d_library(tmp_path):
    c3d = pytest.importorskip("c3d")
    rec = _rec(dropouts=False)
    path = write_c3d(rec, tmp_path / "ours.c3d", units="mm")
    with open(path, "rb") as fh:
        r = c3d.Reader(fh)
        assert [s.strip() for s in r.point_labels] == list(LABELS)
        units = r.get("POINT:UNITS").string_value.strip()
        assert units == "mm"
        frames = [pts[:, :3] / 1e3 for _, pts, _ in r.read_frames()]
    got = np.asarray(frames)
    assert np.max(np.abs(got - rec.positions_m)) < 1e-6


def test_nexus_csv_with_header_rows_parses(tmp_path):
    text = (
        "Trajectories\n400\n"
        ",,Hawk:WR,,,Hawk:S060,,\n"
        "Frame,Sub Frame,X,Y,Z,X,Y,Z\n"
        ",,mm,mm,mm,mm,mm,mm\n"
        "1,0,1.0,2.0,3.0,0.0,60.0,-1.5\n"
        "2,0,1.5,2.5,3.5,,,\n"
        "3,0,2.0,3.0,4.0,0.0,59.0,2.0\n"
        "\nDevices\n"
    )
    p = tmp_path / "nexus.csv"
    p.write_text(text)
    rec = read_recording(p)
    assert rec.labels == ("WR", "S060")
    np.testing.assert_allclose(rec.times_s, [0, 0.0025, 0.005])
    np.testing.assert_allclose(rec.marker("WR")[2], [0.002, 0.003, 0.004])
    np.testing.assert_allclose(rec.marker("S060")[0], [0.0, 0.060, -0.0015])
    assert np.isnan(rec.marker("S060")[1]).all()


def test_writers_round_trip_through_readers(tmp_path):
    rec = _rec()
    for writer, reader in ((write_nexus_csv, read_nexus_csv), (write_long_csv, read_long_csv),
                           (write_c3d, read_c3d)):
        path = writer(rec, tmp_path / f"r_{writer.__name__}.{'c3d' if writer is write_c3d else 'csv'}")
        got = reader(path)
        assert got.labels == rec.labels
        np.testing.assert_array_equal(np.isnan(got.positions_m), np.isnan(rec.positions_m))
        assert np.nanmax(np.abs(got.positions_m - rec.positions_m)) < 1e-6
        np.testing.assert_allclose(got.times_s, rec.times_s, atol=1e-9)


@pytest.mark.parametrize("text, needle", [
    ("time_s,marker,x_mm,y_mm,z_mm\n0,WR,1,2,3\n0.0025,WR,1,two,3\n", "line 3, field y_mm"),
    ("time_s,marker,x_mm,y_mm,z_mm\n0,WR,1,2,3\n0.0025,WR,1,2\n", "line 3"),
    ("time,marker,x,y,z\n0,WR,1,2,3\n", "line 1: header must be"),
    ("time_s,marker,x_mm,y_mm,z_mm\n0,WR,1,2,3\n0,WR,1,2,3\n", "appears twice"),
    ("time_s,marker,x_mm,y_mm,z_mm\n0,,1,2,3\n1,WR,1,2,3\n", "line 2, field marker"),
    ("time_s,marker,x_mm,y_mm,z_mm\n0,WR,1,2,inf\n1,WR,1,2,3\n", "line 2, field z_mm"),
])
def test_malformed_long_csv_names_line_and_field(tmp_path, text, needle):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(ValueError, match=needle):
        read_recording(p)


@pytest.mark.parametrize("lines, needle", [
    (["Trajectories", "fast"], "line 2"),
    (["Trajectories", "400", ",,a:WR,,", "Frame,Sub Frame,X,Y,Q", ",,mm,mm,mm"], "line 4.*X,Y,Z"),
    (["Trajectories", "400", ",,a:WR,,", "Frame,Sub Frame,X,Y,Z", ",,furlong,,", "1,0,1,2,3"], "line 5.*furlong"),
    (["Trajectories", "400", ",,a:WR,,", "Frame,Sub Frame,X,Y,Z", ",,mm,mm,mm", "1,0,1,2,3", "2,0,1,x,3"],
     "line 7, field WR Y"),
    (["Trajectories", "400", ",,a:WR,,", "Frame,Sub Frame,X,Y,Z", ",,mm,mm,mm", "2,0,1,2,3", "1,0,1,2,3"],
     "line 7: frame 1"),
    (["Trajectories", "400", ",,,,", "Frame,Sub Frame,X,Y,Z", ",,mm,mm,mm", "1,0,1,2,3", "2,0,1,2,3"],
     "line 3, column 3: marker name"),
])
def test_malformed_nexus_csv_names_line(tmp_path, lines, needle):
    p = tmp_path / "bad.csv"
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=needle):
        read_recording(p)


def test_malformed_c3d_and_unknown_type(tmp_path):
    p = tmp_path / "junk.c3d"
    p.write_bytes(b"\x02P" + b"\x00" * 100)
    with pytest.raises(ValueError, match="junk.c3d"):
        read_recording(p)
    with pytest.raises(ValueError, match="not supported"):
        read_recording(tmp_path / "x.trc")
    with pytest.raises(ValueError, match="does not exist"):
        read_recording(tmp_path / "missing.csv")


def test_recording_refuses_bad_arrays():
    t = np.arange(4) / 400
    with pytest.raises(ValueError, match="increase strictly"):
        Recording(t[::-1], ("A",), np.zeros((4, 1, 3)))
    with pytest.raises(ValueError, match="inf"):
        Recording(t, ("A",), np.full((4, 1, 3), np.inf))
    with pytest.raises(ValueError, match="repeated"):
        Recording(t, ("A", "A"), np.zeros((4, 2, 3)))


RIG = {
    "schema": "rig/1", "kind": "benchtop",
    "spar": {"length_m": 0.5, "diameter_m": 0.004, "modulus_pa": 134e9, "density_kg_m3": 1600},
    "ccm": {"center_frac": 0.4, "length_m": 0.1143, "mass_kg": 0.0142,
            "cj": {"ks_nm_per_rad": 1.7, "ka_rel": 3.88, "phi_sc_deg": -14, "beta": 0.0014}},
    "markers": {"WR": 0.0, "S060": 0.06, "S500": 0.5},
    "gravity": [0, 0, 9.81], "sample_rate_hz": 400,
}


def test_rig_reads_and_round_trips(tmp_path):
    p = tmp_path / "rig.json"
    p.write_text(json.dumps(RIG))
    rig = read_rig(p)
    assert rig.ccm is not None and rig.ccm.phi_sc_rad == pytest.approx(math.radians(-14))
    assert rig.driver_pair() == ("WR", "S060")
    assert parse_rig(rig.to_dict()).to_dict() == rig.to_dict()
    assert spar_marker_distance("S440") == pytest.approx(0.44)
    assert spar_marker_distance("HEAD") is None


@pytest.mark.parametrize("patch, needle", [
    ({"schema": "rig/2"}, "schema"),
    ({"kind": "wind_tunnel"}, "field kind"),
    ({"spar": {"length_m": 0.5, "diameter_m": 0.004, "modulus_pa": 134e9}}, "density_kg_m3"),
    ({"spar": {"length_m": -0.5, "diameter_m": 0.004, "modulus_pa": 134e9, "density_kg_m3": 1600}},
     "spar.length_m = -0.5 m is outside"),
    ({"markers": {"WR": 0.0, "S060": "far"}}, "markers.S060"),
    ({"markers": {"WR": 0.0, "S900": 0.9}}, "markers.S900 = 0.9 m is outside"),
    ({"ccm": {"center_frac": 0.98, "length_m": 0.1143, "mass_kg": 0.0142,
              "cj": {"ks_nm_per_rad": 1.7, "ka_rel": 3.88, "phi_sc_deg": -14, "beta": 0.0014}}}, "off the"),
    ({"ccm": {"center_frac": 0.4, "length_m": 0.1143, "mass_kg": 0.0142,
              "cj": {"ks_nm_per_rad": 1.7, "ka_rel": 3.88, "phi_sc_deg": 0, "beta": 0.0014}}}, "phi_sc_deg = 0"),
    ({"sample_rate_hz": float("nan")}, "sample_rate_hz"),
    ({"extra": 1}, "extra"),
])
def test_rig_errors_name_the_field(patch, needle):
    bad = {**RIG, **patch}
    with pytest.raises(ValueError, match=needle):
        parse_rig(bad)


def test_rig_file_syntax_error_names_line(tmp_path):
    p = tmp_path / "rig.json"
    p.write_text('{\n "schema": "rig/1",\n "kind": benchtop\n}\n')
    with pytest.raises(ValueError, match="line 3"):
        read_rig(p)


def test_example_session_files_parse_and_average():
    """sessions/benchtop-rig.json + benchtop-recording.c3d (made by scripts/make_example_recording.py)."""
    from pathlib import Path

    from solvers.kinematics.cycles import cycle_average_for_rig

    root = Path(__file__).resolve().parents[1] / "sessions"
    rig = read_rig(root / "benchtop-rig.json")
    rec = read_recording(root / "benchtop-recording.c3d")
    assert set(rig.markers) == set(rec.labels) and len(rec.labels) == 24
    assert rec.sample_rate_hz == pytest.approx(400.0)
    assert 0 < rec.dropout_fraction() < 0.05
    ca = cycle_average_for_rig(rec, rig)
    assert ca.n_cycles == 8 and ca.frequency_hz == pytest.approx(5.3, rel=0.01)
    # the tip follows the driver, its stroke amplified by inertial flex at 5.3 Hz (first mode ~18 Hz):
    # more than a rigid spar's 0.5 m · Δsin φDr, by less than 20 %
    ratio = np.ptp(ca.marker("S500")[:, 2]) / np.ptp(0.5 * np.sin(ca.driver_rad))
    assert 1.0 < ratio < 1.2
