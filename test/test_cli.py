"""The `gear-rig` command line, run as a user would: JSON contracts, plots, clean errors."""

import json
import math
import subprocess
import sys

import pytest

from rigs import bearing, single_shaft_dict, to_yaml


def gear_rig(*args, check=True):
    proc = subprocess.run([sys.executable, "-m", "gear_rig.cli", *args], capture_output=True, text=True, timeout=120)
    if check:
        assert proc.returncode == 0, proc.stderr
    return proc


def test_modal_json_contract():
    out = json.loads(gear_rig("modal", "--json", "--modes", "6").stdout)
    assert out["rigid_body_modes"] == 1
    f = [m["frequency_hz"] for m in out["modes"]]
    assert len(f) == 6 and f == sorted(f) and f[0] > 30   # the default housing's lowest mount mode: 41 Hz
    assert {m["kind"] for m in out["modes"]} <= {"lateral", "torsional", "axial", "coupled", "housing"}
    assert [m["index"] for m in out["modes"]] == list(range(1, 7))


def test_conditions_json_has_twelve(tmp_path):
    out = json.loads(gear_rig("conditions", "--json", "--plot", str(tmp_path / "c.png")).stdout)
    assert [c["condition"] for c in out["conditions"]] == list(range(1, 13))
    assert all(len(c["frequencies_hz"]) == 3 for c in out["conditions"])
    assert (tmp_path / "c.png").stat().st_size > 10_000


def test_campbell_and_modal_plots(tmp_path):
    out = json.loads(gear_rig("campbell", "--max-rpm", "6000", "--points", "8", "--json",
                              "--plot", str(tmp_path / "cb.png")).stdout)
    assert len(out["speeds_rpm"]) == 8 and len(out["frequencies_hz"]) == 10
    for c in out["critical_speeds"]:
        assert 0 < c["rpm"] <= 6000
    gear_rig("modal", "--plot", str(tmp_path / "m.png"))
    assert (tmp_path / "m.png").stat().st_size > 10_000 and (tmp_path / "cb.png").stat().st_size > 10_000


def test_sweep_json():
    out = json.loads(gear_rig("sweep", "--mesh-stiffness", "1e6", "1e9", "4", "--json").stdout)
    assert len(out["stiffness_n_per_m"]) == 4 and len(out["frequencies_hz"][0]) == 3


def test_sweep_grid_diagonal_equals_sweep():
    """The grid with both meshes at one stiffness is the plain sweep at that stiffness."""
    grid = json.loads(gear_rig("sweep", "--mesh-stiffness", "1e7", "1e9", "3", "--grid", "--json").stdout)
    line = json.loads(gear_rig("sweep", "--mesh-stiffness", "1e7", "1e9", "3", "--json").stdout)
    for i in range(3):
        assert grid["frequencies_hz"][i][i] == pytest.approx(line["frequencies_hz"][i], rel=1e-9)


@pytest.mark.parametrize("args, message", [
    (["modal", "/nonexistent/rig.yaml"], "cannot read rig file"),
    (["sweep", "--mesh-stiffness", "1e9", "1e6", "4"], "0 < LO < HI"),
    (["response", "--rpm", "100", "10000", "500", "--instance-seed", "0"], "fewer speeds or fewer mesh orders"),
    (["response", "--rpm", "100", "10000", "5", "--instance-seed", "-1"], "--instance-seed must be >= 0"),
])
def test_errors_are_one_line_without_traceback(args, message):
    proc = gear_rig(*args, check=False)
    assert proc.returncode == 2
    assert message in proc.stderr and "Traceback" not in proc.stderr


def test_bad_rig_file_names_key_path(tmp_path):
    from gear_rig.resources import default_config_path
    text = default_config_path().read_text().replace("kxx_n_per_m: 3.0e9, kyy_n_per_m: 3.0e9, kzz_n_per_m: 1.67e9,",
                                                     "kxx_n_per_m: -3.0, kyy_n_per_m: 3.0e9, kzz_n_per_m: 1.67e9,", 1)
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    proc = gear_rig("modal", str(bad), check=False)
    assert proc.returncode == 2
    assert "bearings[0].kxx_n_per_m must be > 0, got -3.0" in proc.stderr


def test_response_json_contract_and_peaks_match_modes():
    out = json.loads(gear_rig("response", "--excitation", "te", "--rpm", "500", "6000", "80", "--torque", "50",
                              "--json").stdout)
    modes = json.loads(gear_rig("modal", "--json", "--modes", "60").stdout)["modes"]
    assert len(out["speeds_rpm"]) == 80 and set(out["mesh_force_n"]) == {"mesh12", "mesh34"}
    assert set(out["gear_amplitude_m"]["gear1"]) == {"x", "y", "z"}
    assert out["peaks"], "the TE response of the default rig has resonance peaks"
    for p in out["peaks"]:
        mode = modes[p["mode_index"] - 1]
        assert mode["frequency_hz"] == pytest.approx(p["frequency_hz"], rel=0.02)


def test_building_the_parser_imports_no_heavy_layer():
    """Every `gear-rig` call builds the full parser: it must not pull in ROS, the engine or matplotlib
    (the engine alone costs ~0.6 s of scipy.signal import), so each subcommand imports lazily."""
    code = ("import sys; import gear_rig.cli as c; c.build_parser(); "
            "print(sorted(m for m in ('rclpy', 'gear_rig.engine', 'matplotlib', 'scipy.signal', 'mcap') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_response_of_a_rotor_without_gears_reports_its_resonance(tmp_path):
    """Issue 13, defect 3: peaks came from mesh forces only, so a rotor without gears reported none. An unbalanced
    disk on a shaft peaks at its first critical speed, in the disk's x and y amplitudes."""
    rig = single_shaft_dict(length_m=0.8, outer_diameter_m=0.04, elements=8,
                            bearings=[bearing("left", 0, 1e8, kzz_n_per_m=1e8), bearing("right", 8, 1e8)],
                            disks=[{"name": "disk", "shaft": "rotor", "node": 4, "mass_kg": 8.0,
                                    "polar_inertia_kg_m2": 0.04, "eccentricity_m": 1e-5}])
    rig["damping"] = {"damping_ratio": 0.02, "modes": [1, 3]}
    path = tmp_path / "rotor.yaml"
    path.write_text(to_yaml(rig))
    first = json.loads(gear_rig("modal", str(path), "--json", "--modes", "1").stdout)["modes"][0]
    f1_rpm = 60.0 * first["frequency_hz"]
    out = json.loads(gear_rig("response", str(path), "--excitation", "unbalance", "--rpm", str(0.5 * f1_rpm),
                              str(1.5 * f1_rpm), "101", "--json").stdout)
    assert out["mesh_force_n"] == {}
    curves = {p["curve"] for p in out["peaks"]}
    assert {"disk.x", "disk.y"} <= curves, out["peaks"]
    for p in out["peaks"]:
        assert p["quantity"] == "amplitude" and p["body"] == "disk" and p["amplitude_m"] > 0
        assert p["mode_index"] == 1 and p["frequency_hz"] == pytest.approx(first["frequency_hz"], rel=0.02)
        assert p["rpm"] == pytest.approx(f1_rpm, rel=0.02)
    text = gear_rig("response", str(path), "--excitation", "unbalance", "--rpm", str(0.5 * f1_rpm),
                    str(1.5 * f1_rpm), "101").stdout
    assert "peak disk x, y at" in text and "-> mode 1" in text


def test_modal_of_an_undamped_rig_prints_zero_damping_not_minus_zero(tmp_path):
    """An undamped rotor's modes have zeta = 0 exactly: the eigen-solve's round-off (|zeta| ~ 1e-13, of either sign)
    neither prints as -0.0000 nor reaches the JSON."""
    path = tmp_path / "undamped.yaml"
    path.write_text(to_yaml(single_shaft_dict(bearings=[bearing("a", 0, 1e8), bearing("b", 20, 1e8)])))
    for method in ("reduced", "full"):
        text = gear_rig("modal", str(path), "--speed-rpm", "3000", "--method", method).stdout
        assert "-0.0000" not in text and " 0.0000 " in text
        out = json.loads(gear_rig("modal", str(path), "--speed-rpm", "3000", "--method", method, "--json").stdout)
        assert all(m["damping_ratio"] == 0.0 for m in out["modes"])


def test_te_response_of_the_default_rig_states_its_load_and_is_not_empty():
    """Issue 19 item 13: without --torque the TE response took 0 N m and printed 'harmonics: none' and 0 N. It now
    takes a stated default load (100 N m) and says it, and the harmonic balance of the contact meshes has lines."""
    text = gear_rig("response", "--excitation", "te", "--rpm", "2000", "3000", "3").stdout
    assert "harmonics: none" not in text
    assert "load torque 100 N m (the default; --torque N_M to change)" in text
    assert "ideal teeth: no ISO 1328 tooth errors (--instance-seed N adds" in text
    forces = [float(line.split("force")[1].split("N")[0]) for line in text.splitlines() if "max dynamic mesh" in line]
    assert len(forces) == 2 and min(forces) > 1.0


def test_response_json_gives_every_harmonics_complex_amplitude_and_the_tooth_errors_of_an_instance():
    """Issue 20 items 2-3: --json lists each line's complex 0-peak amplitude per speed for every mesh and body
    (their magnitudes summed are the reported amplitudes), and --instance-seed adds that gearbox's tooth errors: the
    lines at shaft orders around the mesh frequencies, different for another gearbox."""
    ideal = json.loads(gear_rig("response", "--excitation", "te", "--rpm", "3000", "3000", "1", "--json").stdout)
    assert "ideal teeth" in ideal["load"] and ideal["load_torque_n_m"] == 100.0
    lines = ideal["lines"]
    assert [x["name"] for x in lines] == ideal["harmonics"]
    total = sum(math.hypot(*x["mesh_force_n"]["mesh12"][0]) for x in lines)
    assert total == pytest.approx(ideal["mesh_force_n"]["mesh12"][0], rel=1e-9)
    gear1_z = sum(math.hypot(*x["displacement_m"]["gear1"]["z"][0]) for x in lines)
    assert gear1_z == pytest.approx(ideal["gear_amplitude_m"]["gear1"]["z"][0], rel=1e-9)
    a, b = (json.loads(gear_rig("response", "--excitation", "te", "--rpm", "3000", "3000", "1", "--json",
                                "--instance-seed", seed).stdout) for seed in ("0", "1"))
    assert "tooth errors of gearbox 0" in a["load"] and len(a["lines"]) > 10 * len(lines)
    assert any(" x" not in x["name"] for x in a["lines"])          # sidebands: not a mesh harmonic
    assert a["mesh_force_n"]["mesh12"] != b["mesh_force_n"]["mesh12"]
