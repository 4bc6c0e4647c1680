"""``aeroprim certify``: DMP target, primitive files, the library, the UAV closed loop, refusals."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from aeroprim.analysis import ContractionCertificate
from aeroprim.analysis._quadrotor_certificate import QUADROTOR_ROTORPY_MODEL, ROTORPY_TUBE
from aeroprim.cli import app
from aeroprim.primitives import DMPParams, fit_dmp, save_dmp

runner = CliRunner()


def _run(*args: str) -> dict:
    res = runner.invoke(app, ["certify", *args, "--json"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


def _dmp():
    t = np.linspace(0.0, 2.0, 101)
    return fit_dmp(t, np.stack([np.sin(t), t], 1), params=DMPParams(n_basis=10)).dmp


def test_dmp_target_analytic_rate() -> None:
    out = _run("dmp", "--scale", "100")
    assert out["contracting"] is True and out["method"] == "dmp-jordan"
    assert out["rate"] == pytest.approx(12.5 * (1.0 - 1.0 / 100.0))
    assert out["rigorous"] is True and out["subject"] == "transformation_system"
    failing = _run("dmp", "--metric", "identity")
    assert failing["contracting"] is False and failing["rate"] < 0
    assert _run("dmp", "--tau", "2", "--scale", "1e6")["rate"] == pytest.approx(6.25, abs=1e-3)


def test_primitive_file_and_library(tmp_path: Path) -> None:
    dmp = _dmp()
    path = tmp_path / "p.npz"
    save_dmp(path, dmp)
    out = _run(str(path), "--scale", "50")
    # tau = duration = 2 s: limit alpha_z / (2 tau) = 6.25
    assert out["contracting"] and out["rate"] < 6.25 and len(out["state_names"]) == 4
    from aeroprim.library import open_library

    lib_path = tmp_path / "lib.sqlite"
    with open_library(lib_path) as lib:
        lib.add("sweep", dmp, system="uav2d")
    stored = _run("sweep", "--library", str(lib_path), "--store", "--scale", "50")
    assert stored["target"] == "library:sweep" and stored["rate"] == pytest.approx(out["rate"])
    with open_library(lib_path) as lib:
        cert = ContractionCertificate.from_dict(lib.get("sweep").certificate)
    assert cert.rate == pytest.approx(out["rate"]) and cert.method == "dmp-jordan"


def test_uav_closed_loop_target() -> None:
    out = _run("uav2d")
    assert out["contracting"] is True and out["method"] == "sdp" and 0 < out["rate"] <= 1.0


def test_errors_are_one_line_exit_2(tmp_path: Path) -> None:
    res = runner.invoke(app, ["certify", "nothing-like-this", "--json"])
    assert res.exit_code == 2 and "target" in res.output
    res = runner.invoke(app, ["certify", "dmp", "--metric", "magic"])
    assert res.exit_code == 2 and "metric" in res.output
    res = runner.invoke(app, ["certify", "dmp", "--store"])
    assert res.exit_code == 2 and "--library" in res.output


def test_certify_what_flies(tmp_path: Path) -> None:
    """--system certifies the closed loop (vehicle + controller + primitive) and says why not; the library
    keeps which of the two certificates it stores."""
    t = np.linspace(0.0, 8.0, 401)
    s = t / 4.0
    shape = np.where(s < 1.0, 10 * s**3 - 15 * s**4 + 6 * s**5, 1.0)
    y = np.radians(np.stack([2.0 * shape, 2.0 * shape], 1))
    dmp = fit_dmp(t, y, params=DMPParams(n_basis=20), state_names=["alpha", "gamma"], units=["rad", "rad"]).dmp
    path = tmp_path / "pitch.npz"
    save_dmp(path, dmp)
    flown = _run(str(path), "--system", "helicopter")
    assert flown["subject"] == "closed_loop" and flown["contracting"] is True and flown["why_not"] == ""
    assert flown["target"].endswith("flown on helicopter") and len(flown["state_names"]) == 6
    alone = _run(str(path))
    assert alone["subject"] == "transformation_system"
    from aeroprim.library import open_library

    lib_path = tmp_path / "lib.sqlite"
    with open_library(lib_path) as lib:
        lib.add("pitch", dmp, system="helicopter")
    _run("pitch", "--library", str(lib_path), "--store", "--system", "helicopter")
    with open_library(lib_path) as lib:
        assert ContractionCertificate.from_dict(lib.get("pitch").certificate).subject == "closed_loop"
    bad = runner.invoke(app, ["certify", str(path), "--system", "helicopter", "--controller", "iol", "--json"])
    assert bad.exit_code != 0 and "--controller" in bad.output
    lonely = runner.invoke(app, ["certify", str(path), "--controller", "fl", "--json"])
    assert lonely.exit_code != 0 and "--system" in lonely.output


@pytest.mark.slow
def test_quadrotor_closed_loop_of_a_library_primitive(tmp_path: Path) -> None:
    from aeroprim.cli._schemas import check_json
    from aeroprim.library import open_library
    from aeroprim.sim import minsnap_primitives, store_quadrotor_primitives

    fits = minsnap_primitives(np.array([0.0, 0.0, 1.0, 0.0]), np.array([[1.0, -0.5, 1.5, 0.2]]), duration=3.0)
    lib_path = tmp_path / "lib.sqlite"
    with open_library(lib_path) as lib:
        store_quadrotor_primitives(lib, fits, ["hop"])
    out = _run("hop", "--library", str(lib_path), "--system", "quadrotor")
    assert check_json("certify", out) == []
    assert out["target"] == "library:hop flown on quadrotor" and out["subject"] == "closed_loop"
    assert out["region"] == "tube" and out["contracting"] and out["rate"] > 0 and out["why_not"] == ""
    assert "SE3Control" in out["system"] and "initial deviations within" in out["notes"]
    region = out["covered_region"]  # SI: m, m/s, rad, rad/s
    assert 0 < region["initial_all_axes"]["position_m"] <= region["tube"]["position_m"]
    assert region["tube"]["attitude_rad"] == pytest.approx(ROTORPY_TUBE.attitude, rel=1e-6)  # RotorPy's rotors in
    assert region["model"] == QUADROTOR_ROTORPY_MODEL and "rotor_speed_rad_s" in region["tube"]
    human = runner.invoke(app, ["certify", "hop", "--library", str(lib_path), "--system", "quadrotor"],
                          env={"COLUMNS": "80"})
    assert human.exit_code == 0, human.output
    assert "tube" in human.output and "covers all axes" in human.output and "deg" in human.output
    assert max(len(line) for line in human.output.splitlines()) <= 80
    squeezed = re.sub(r"[^A-Za-z0-9]", "", human.output)  # the model text once (its row), not again in the notes
    assert squeezed.count(re.sub(r"[^A-Za-z0-9]", "", QUADROTOR_ROTORPY_MODEL)) == 1
    assert "certified time span" in human.output and region["t_span_s"][1] <= region["maneuver_end_s"]
    assert region["flight_dt_s"] == 0.01 and region["rotorpy_flight_covered"] is False  # fly's 100 Hz: not covered
    longest = region["longest_covered_flight_dt_s"]
    assert longest is not None and 0 < longest < 0.01 and "rotorpy flight" in human.output


def test_the_human_notes_drop_what_the_table_shows() -> None:
    from aeroprim.cli._certify import _notes_without, _span_text

    notes = "tube: x; model: rigid body; why"
    assert _notes_without(notes, "why", "rigid body") == "tube: x"
    assert _notes_without(notes, "", None) == notes
    text = _span_text({"t_span_s": [0.0, 3.12], "maneuver_end_s": 3.125})
    assert text == "[0, 3.12] s of the maneuver's 3.125 s, nothing after"
    assert _span_text({"t_span_s": [0.0, 1.0], "maneuver_end_s": None}) == "[0, 1] s"


def test_tube_needs_the_quadrotor(tmp_path: Path) -> None:
    res = runner.invoke(app, ["certify", "uav2d", "--tube", "0.005,0.015,0.3,0.3", "--json"])
    assert res.exit_code != 0 and "--tube" in res.output and "quadrotor" in res.output
    res = runner.invoke(app, ["certify", "uav2d", "--flight-dt", "0.001", "--json"])
    assert res.exit_code != 0 and "--flight-dt" in res.output and "quadrotor" in res.output


def test_the_rotorpy_flight_row_says_what_is_covered() -> None:
    from aeroprim.cli._certify import _flight_text

    covered = {"flight_dt_s": 4e-5, "rotorpy_flight_covered": True, "flight_initial_radius": 0.312,
               "hold_drift": 1.2, "longest_covered_flight_dt_s": 4e-5}
    assert _flight_text(covered) == ("covered at a 4e-05 s control period (from within 0.312 of the nominal in the "
                                     "metric); covered up to 4e-05 s (2.5e+04 Hz, --flight-dt)")
    uncovered = {"flight_dt_s": 0.01, "rotorpy_flight_covered": False, "flight_initial_radius": None,
                 "hold_drift": 309.0, "longest_covered_flight_dt_s": None}
    assert _flight_text(uncovered) == "not covered at a 0.01 s control period"
    assert _flight_text({"flight_dt_s": 0.01, "hold_drift": None, "longest_covered_flight_dt_s": None}) is None


def _curve(duration: float):
    t = np.linspace(0.0, duration, 401)
    s = t / duration
    shape, rate = 10 * s**3 - 15 * s**4 + 6 * s**5, 30 * s**2 * (1 - s) ** 2
    beta = np.arctan2(2 * shape * rate, rate + 1e-12)
    return fit_dmp(t, np.stack([shape, shape**2, beta], 1), params=DMPParams(n_basis=30),
                   state_names=["x", "y", "beta"], units=["m", "m", "rad"]).dmp


def test_a_uav2d_primitive_is_certified_as_flown_while_it_moves(tmp_path: Path) -> None:
    """certify NAME --system uav2d: the IO-linearized loop in its linearizing coordinates, over the part of the
    flight where the UAV moves (said in a row at 80 columns); too fast a primitive says why not; --span."""
    from aeroprim.cli._schemas import check_json
    from aeroprim.library import open_library

    lib_path = tmp_path / "lib.sqlite"
    with open_library(lib_path) as lib:
        lib.add("slow", _curve(12.0), system="uav2d")
        lib.add("fast", _curve(3.0), system="uav2d")
    out = _run("slow", "--library", str(lib_path), "--system", "uav2d")
    assert check_json("certify", out) == []
    assert out["contracting"] and 0.9 < out["rate"] <= 1.0 and out["why_not"] == ""
    assert out["state_names"] == ["x", "y", "v_cos_beta", "v_sin_beta"] and 0 < out["t_span"][0] < out["t_span"][1]
    human = runner.invoke(app, ["certify", "slow", "--library", str(lib_path), "--system", "uav2d"],
                          env={"COLUMNS": "80"})
    assert human.exit_code == 0, human.output
    assert "certified time span" in human.output and "of the maneuver's 12 s" in human.output
    assert max(len(line) for line in human.output.splitlines()) <= 80
    bad = _run("fast", "--library", str(lib_path), "--system", "uav2d")
    assert not bad["contracting"] and "the primitive's own path turns at" in bad["why_not"]
    # it says at which duration the same path is flown and certified, and how to store that
    retimed = bad["retimed"]
    assert retimed["contracting"] and retimed["duration_s"] > 3.0 and 0.9 < retimed["rate"] <= 1.0
    assert retimed["command"] == f"aeroprim library retime fast --duration {retimed['duration_s']:g}"
    res = runner.invoke(app, [*retimed["command"].split()[1:], "--library", str(lib_path), "--json"])
    assert res.exit_code == 0, res.output
    stored = json.loads(res.stdout)
    assert check_json("library retime", stored) == [] and stored["revision"] == 2
    assert stored["factor"] == pytest.approx(retimed["duration_s"] / 3.0)
    again = _run("fast", "--library", str(lib_path), "--system", "uav2d")
    assert again["contracting"] and again["rate"] == pytest.approx(retimed["rate"]) and "retimed" not in again
    text = runner.invoke(app, ["certify", "fast", "--library", str(lib_path), "--system", "uav2d", "--json"])
    assert text.exit_code == 0
    with open_library(lib_path) as lib:
        assert lib.get("fast", 1).dmp.duration == pytest.approx(3.0)  # the old revision is kept
    res = runner.invoke(app, ["library", "retime", "fast", "--library", str(lib_path)])
    assert res.exit_code == 2 and "--duration/--factor" in res.output
    whole = _run("slow", "--library", str(lib_path), "--system", "uav2d", "--span", "2:10")
    assert whole["t_span"] == [2.0, 10.0] and whole["state_names"] == ["x", "y", "beta", "v"]
    for args, word in ((["--span", "3:1"], "--span"), (["--span", "soon"], "--span")):
        res = runner.invoke(app, ["certify", "slow", "--library", str(lib_path), "--system", "uav2d", *args])
        assert res.exit_code == 2 and word in res.output, res.output
    res = runner.invoke(app, ["certify", "slow", "--library", str(lib_path), "--span", "moving"])
    assert res.exit_code == 2 and "--system uav2d or helicopter" in res.output
