"""Tests of `railwind qsa`, `railwind cwc` and `railwind safe-speed`."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from railwind_ros.cli import main
from railwind_ros.data import data_path


def _json(capsys: pytest.CaptureFixture[str], argv: list[str]) -> dict:
    assert main(argv) == 0
    out = capsys.readouterr().out
    lines = [ln for ln in out.splitlines() if ln.strip()]
    assert len(lines) == 1, out  # exactly one JSON object
    return json.loads(lines[0])


def test_qsa_json_has_d_loads_and_displacements(capsys) -> None:
    d = _json(
        capsys,
        ["qsa", "--vehicle", "e233", "--wind-speed-mps", "25", "--train-speed-kmh", "80", "--json"],
    )
    for key in (
        "d_static",
        "p_l_n",
        "p0_n",
        "y_b_m",
        "z_b_m",
        "phi_b_rad",
        "side_force_n",
        "lift_force_n",
        "rolling_moment_nm",
    ):
        assert isinstance(d[key], float), key
    assert 0.0 < d["d_static"] < 1.5
    assert d["p_l_n"] == pytest.approx(d["p0_n"] * (1 - d["d_static"]))


def test_qsa_text_output_lists_every_quantity(capsys) -> None:
    assert (
        main(
            [
                "qsa",
                "--vehicle",
                "model-103",
                "--wind-speed-mps",
                "8.8",
                "--train-speed-kmh",
                "9.8",
                "--curve-radius-m",
                "60",
                "--cant-m",
                "0.0085",
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    for label in ("D (wheel", "P_L", "P0", "y_B", "z_B", "phi_B", "F_S", "F_L", "M_R"):
        assert label in out


def test_qsa_curve_options_change_the_answer(capsys) -> None:
    base = [
        "qsa",
        "--vehicle",
        "e233",
        "--wind-speed-mps",
        "20",
        "--train-speed-kmh",
        "100",
        "--json",
    ]
    straight = _json(capsys, base)["d_static"]
    curve = _json(capsys, [*base, "--curve-radius-m", "600", "--cant-m", "0.085"])["d_static"]
    assert curve > straight  # 100 km/h is above the balancing speed of R = 600 m, c = 85 mm
    emb = _json(capsys, [*base, "--ground", "embankment"])["d_static"]
    assert emb > straight


def test_cwc_json_and_plot(capsys, tmp_path: Path) -> None:
    png = tmp_path / "cwc.png"
    d = _json(
        capsys,
        [
            "cwc",
            "--vehicle",
            "e233",
            "--speeds-kmh",
            "0:160:10",
            "--limit",
            "1.0",
            "--json",
            "--plot",
            str(png),
        ],
    )
    assert d["train_speed_kmh"] == [float(v) for v in range(0, 161, 10)]
    assert len(d["critical_wind_mps"]) == 17
    assert d["limit"] == 1.0
    assert all(
        a > b for a, b in zip(d["critical_wind_mps"], d["critical_wind_mps"][1:], strict=False)
    )
    assert png.stat().st_size > 1000
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_cwc_text_output(capsys) -> None:
    assert main(["cwc", "--vehicle", "e233", "--speeds-kmh", "0,60,120"]) == 0
    out = capsys.readouterr().out
    assert "critical wind" in out
    assert "120.0" in out


def test_safe_speed_json_round_trips_cwc(capsys) -> None:
    c = _json(capsys, ["cwc", "--vehicle", "e233", "--speeds-kmh", "70", "--json"])
    u = c["critical_wind_mps"][0]
    s = _json(capsys, ["safe-speed", "--vehicle", "e233", "--wind-speed-mps", repr(u), "--json"])
    assert s["safe_speed_kmh"] == pytest.approx(70.0, abs=1e-5)
    assert s["d_static_at_safe_speed"] == pytest.approx(0.9, abs=1e-6)


def test_safe_speed_is_the_warnings_advice_with_the_multibody_steady_factor_at_low_speed(capsys) -> None:
    s = _json(capsys, ["safe-speed", "--vehicle", "e233", "--wind-speed-mps", "34", "--json"])
    assert 0 < s["safe_speed_mps"] < s["safe_speed_quasi_static_mps"]  # about 37 vs 40 km/h
    assert s["steady_factor_at_safe_speed"] > 1.0
    assert s["d_static_at_safe_speed"] * s["steady_factor_at_safe_speed"] == pytest.approx(0.9, abs=2e-3)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["qsa", "--vehicle", "tgv", "--wind-speed-mps", "10", "--train-speed-kmh", "10"],
            "unknown vehicle 'tgv'",
        ),
        (
            ["qsa", "--vehicle", "e233", "--wind-speed-mps", "10", "--train-speed-kmh", "-5"],
            "--train-speed-kmh: value must be in [0, 400] km/h",
        ),
        (
            ["qsa", "--vehicle", "e233", "--wind-speed-mps", "-1", "--train-speed-kmh", "5"],
            "--wind-speed-mps: value must be in [0, 80] m/s",
        ),
        (
            [
                "qsa",
                "--vehicle",
                "e233",
                "--wind-speed-mps",
                "10",
                "--train-speed-kmh",
                "5",
                "--yaw-deg",
                "190",
            ],
            "--yaw-deg: value must be in [0, 180] deg",
        ),
        (
            [
                "qsa",
                "--vehicle",
                "model-103",
                "--ground",
                "embankment",
                "--wind-speed-mps",
                "5",
                "--train-speed-kmh",
                "5",
            ],
            "no aerodynamic table",
        ),
        (["cwc", "--vehicle", "e233", "--speeds-kmh", "10:0:5"], "START <= STOP"),
        (["cwc", "--vehicle", "e233", "--limit", "0"], "--limit: value must be in (0, 1]"),
        (
            ["safe-speed", "--vehicle", "e233", "--wind-speed-mps", "nan"],
            "--wind-speed-mps: must be a number, got nan",
        ),
    ],
)
def test_bad_input_is_one_line_and_exit_2(capsys, argv, message) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_vehicle_file_with_missing_field_or_wrong_unit_is_named(capsys, tmp_path: Path) -> None:
    doc = yaml.safe_load(data_path("vehicles", "e233.yaml").read_text(encoding="utf-8"))
    doc["bogie"]["h_gt"]["unit"] = "kg"
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(doc), encoding="utf-8")
    assert (
        main(["qsa", "--vehicle", str(bad), "--wind-speed-mps", "10", "--train-speed-kmh", "10"])
        == 2
    )
    assert "h_gt: unit 'kg' is a mass, expected a length" in capsys.readouterr().err
    del doc["bogie"]["h_gt"]
    bad.write_text(yaml.safe_dump(doc), encoding="utf-8")
    assert main(["cwc", "--vehicle", str(bad)]) == 2
    assert "h_gt: missing field" in capsys.readouterr().err


def test_real_process_exits_non_zero_without_traceback() -> None:
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "railwind_ros.cli",
            "qsa",
            "--vehicle",
            "nope",
            "--wind-speed-mps",
            "1",
            "--train-speed-kmh",
            "1",
        ],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert proc.returncode == 2
    assert "unknown vehicle 'nope'" in proc.stderr
    assert "Traceback" not in proc.stderr
