"""`gear-rig simulate` and `gear-rig report` run as a user would: .npz and .mcap outputs agree, seeds are
deterministic, the .mcap is a rosbag2-compatible recording that an independent reader opens, errors are one line."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gear_rig.recording import load_run
from gear_rig.recording.npz_run import load_npz_run

REPO = Path(__file__).resolve().parent.parent
SCENARIOS = REPO / "config" / "scenarios"
FS = "5000"


def gear_rig(*args, check=True):
    proc = subprocess.run([sys.executable, "-m", "gear_rig.cli", *map(str, args)], capture_output=True, text=True,
                          timeout=300, cwd=REPO)
    if check:
        assert proc.returncode == 0, proc.stderr
    return proc


def simulate(out, *extra, scenario="tooth_crack.yaml", duration="1.2"):
    args = ["simulate", "--duration", duration, "--sample-rate", FS, "--out", out, *extra]
    if scenario:
        args += ["--scenario", SCENARIOS / scenario]
    return gear_rig(*args)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("sim")
    out = {}
    for name in ("a.npz", "a.mcap"):
        proc = simulate(d / name, "--seed", "11")
        assert "wrote" in proc.stdout and "fault change" in proc.stdout
        out[name] = d / name
    out["dir"] = d
    return out


def test_npz_and_mcap_hold_the_same_run(runs):
    a, b = load_npz_run(runs["a.npz"]), load_run(runs["a.mcap"])
    assert a.samples.shape == b.samples.shape == (6000, len(a.channel_names))
    assert np.array_equal(a.samples, b.samples)
    assert a.channel_names == b.channel_names and a.channel_units == b.channel_units
    assert a.channel_names[0] == "time" and a.channel_units[0] == "s"
    assert "mesh12.force" in a.channel_names and a.channel_units[a.channel_names.index("mesh12.force")] == "N"
    assert a.sample_rate_hz == b.sample_rate_hz == 5000.0
    assert not b.gaps and not b.truncated
    assert a.config_yaml == b.config_yaml and "name: cm_rig" in b.config_yaml     # the built-in CM gearbox
    params = json.loads(b.metadata["parameters_json"])
    assert params["sample_rate_hz"] == 5000.0 and params["seed"] == 11 and b.metadata["seed"] == "11"
    assert params["version"] == b.metadata["version"]
    # commands at the sample where the scenario sets them (3000 rpm, 100 N m at t = 0), fault change at 1 s
    for run in (a, b):
        np.testing.assert_allclose(run.commands["/gear_rig/cmd/speed"], [[0.0, 3000 * np.pi / 30]])
        np.testing.assert_allclose(run.commands["/gear_rig/cmd/torque"], [[0.0, 100.0]])
        assert [t for t, _ in run.fault_timeline] == [0.0, 1.0]
        assert run.fault_timeline[0][1]["faults"]["tooth_defects"] == []
        assert run.fault_timeline[1][1]["faults"]["tooth_defects"][0]["gear"] == "gear1"
        assert run.fault_timeline[1][1]["sample_index"] == 5000
    speed = a.samples[:, a.channel_names.index("shaft1.speed")]
    # a t = 0 scenario speed is the initial state: the motor drive holds it from the first sample, within the run's
    # set-point offset and the speed loop's response to the load fluctuation (docs/variability.md)
    np.testing.assert_allclose(speed, 3000 * np.pi / 30, rtol=0.01)


def test_ramp_commands_are_logged_where_they_change(tmp_path):
    out = tmp_path / "ramp.mcap"
    simulate(out, scenario="speed_ramp.yaml", duration="1.6")
    run = load_run(out)
    speed = run.commands["/gear_rig/cmd/speed"]
    # a ramp is one command: logged at its start (the old value) and where it ends (here: the end of the run,
    # 1.4 s into the 4 s ramp to 6000 rpm), so a line through the points is the commanded ramp
    np.testing.assert_allclose(speed, [[0.0, 0.0], [0.2, 0.0], [1.6, 6000 * 2 * np.pi / 60 * 1.4 / 4.0]])
    np.testing.assert_allclose(run.commands["/gear_rig/cmd/torque"], [[0.0, 20.0], [1.5, 100.0]])
    # log times are simulation time: every command time is a sample time
    np.testing.assert_allclose(speed[:, 0] * 5000, np.round(speed[:, 0] * 5000), atol=1e-6)


def test_seed_determinism(runs):
    d = runs["dir"]
    simulate(d / "b.npz", "--seed", "11")
    simulate(d / "c.npz", "--seed", "12")
    a, b, c = (np.load(d / n)["data"] for n in ("a.npz", "b.npz", "c.npz"))
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    # the seed is the run's day on the CM gearbox: the mechanics differ too (docs/variability.md) ...
    names = list(np.load(d / "a.npz")["names"])
    k = names.index("mesh12.force")
    assert not np.array_equal(a[:, k], c[:, k])
    # ... while on the paper's rig (no variability, an ideal drive) with the healthy bearings' emission and the
    # tooth friction off (their roughness, film and friction coefficient are the run seed's too) only the noisy
    # sensor channels differ
    from gear_rig.engine import Engine, EngineSettings
    from gear_rig.model.assembly import assemble
    from gear_rig.model.config_load import load_config
    paper = assemble(load_config(REPO / "config" / "three_shaft_rig.yaml"))
    st = EngineSettings(sample_rate_hz=float(FS), initial_speed_rad_s=3000 * math.pi / 30, initial_torque_n_m=100.0,
                        bearing_emission=False, mesh_friction=False)
    p, q = (Engine(paper, st, seed=seed).step(3000).data.copy() for seed in (11, 12))
    k = [c.name for c in Engine(paper, st, seed=11).channels].index("mesh12.force")
    assert np.array_equal(p[:, k], q[:, k]) and not np.array_equal(p, q)


def test_mcap_opens_in_rosbags(runs):
    from rosbags.highlevel import AnyReader

    npz = np.load(runs["a.npz"])
    with AnyReader([runs["a.mcap"]]) as reader:
        topics = {c.topic: c for c in reader.connections}
        assert topics["/gear_rig/vibration"].msgtype == "std_msgs/msg/Float64MultiArray"
        assert topics["/gear_rig/cmd/speed"].msgtype == "std_msgs/msg/Float64"
        assert topics["/gear_rig/cmd/torque"].msgtype == "std_msgs/msg/Float64"
        assert topics["/gear_rig/fault_state"].msgtype == "std_msgs/msg/String"
        blocks, times = [], []
        conns = [topics["/gear_rig/vibration"]]
        for conn, t_ns, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            n, c = msg.layout.dim[0].size, msg.layout.dim[1].size
            blocks.append(np.asarray(msg.data).reshape(n, c))
            times.append(t_ns)
        faults = [json.loads(reader.deserialize(raw, conn.msgtype).data)
                  for conn, _, raw in reader.messages(connections=[topics["/gear_rig/fault_state"]])]
    data = np.vstack(blocks)
    assert np.array_equal(data, npz["data"])
    # log time of each block = its first sample's simulation time in ns
    np.testing.assert_allclose(np.array(times) * 1e-9, [b[0, 0] for b in blocks], atol=1e-9)
    assert [f["sim_time_s"] for f in faults] == [0.0, 1.0]


def test_report_writes_pngs(runs, tmp_path):
    proc = gear_rig("report", runs["a.mcap"], "--plot", tmp_path / "mcap")
    assert "mesh12 mesh (22 teeth on shaft1): 11" in proc.stdout      # 1100 Hz within the set point's offset
    assert "mesh12 teeth 22:47: hunting tooth" in proc.stdout
    assert "fault change at 1 s" in proc.stdout
    for name in ("waveforms", "spectra", "orbits"):
        assert (tmp_path / "mcap" / f"{name}.png").stat().st_size > 20_000
    assert not (tmp_path / "mcap" / "spectrogram.png").exists()   # constant speed
    ramp = tmp_path / "ramp.npz"
    simulate(ramp, scenario="speed_ramp.yaml", duration="1.0")
    figs = json.loads(gear_rig("report", ramp, "--plot", tmp_path / "ramp", "--json").stdout)
    assert sorted(Path(p).name for p in figs["figures"]) == ["orbits.png", "spectra.png", "spectrogram.png",
                                                              "waveforms.png"]
    assert all(Path(p).stat().st_size > 20_000 for p in figs["figures"])


@pytest.mark.parametrize("text, words", [
    ("events:\n  - {time_s: 0.0, speed_rmp: 3000}\n", ["speed_rmp", "events[0]"]),
    ("events:\n  - {time_s: 0.5, faults: {tooth_defects: [{gear: gear9, tooth: 1, severity: 0.2}]}}\n",
     ["gear9", "tooth_defects[0].gear"]),
    ("events:\n  - {time_s: 0.0, faults: {bearing_stiffness_loss: [{bearing: b1a, fraction: 1.5}]}}\n",
     ["fraction"]),
    ("name: x\nevnts: []\n", ["evnts"]),
    ("events:\n  - {time_s: -1, torque_n_m: 5}\n", ["time_s"]),
])
def test_bad_scenario_is_one_line_exit_2(tmp_path, text, words):
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    proc = gear_rig("simulate", "--scenario", bad, "--duration", "0.1", "--sample-rate", FS,
                    "--out", tmp_path / "x.npz", check=False)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("gear-rig simulate: error:"), proc.stderr
    assert all(w in lines[0] for w in words), lines[0]
    assert not (tmp_path / "x.npz").exists()


def test_bad_inputs_exit_2(tmp_path):
    for args in (["--scenario", tmp_path / "missing.yaml"], ["--out", tmp_path / "x.csv"]):
        full = ["simulate", "--duration", "0.1", "--sample-rate", FS, "--out", tmp_path / "x.npz", *args]
        proc = gear_rig(*full, check=False)
        assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    bad_rig = tmp_path / "rig.yaml"
    bad_rig.write_text("name: r\nshafts: []\nbogus_key: 1\n")
    proc = gear_rig("simulate", bad_rig, "--duration", "0.1", "--out", tmp_path / "x.npz", check=False)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    proc = gear_rig("report", tmp_path / "nothing.mcap", "--plot", tmp_path, check=False)
    assert proc.returncode == 2 and "nothing.mcap" in proc.stderr, proc.stderr


def test_from_recording_reproduces_sample_for_sample(tmp_path):
    """`simulate --from run.mcap` re-runs a recording from what the file alone carries: exact samples with the
    recorded step size, samples equal to rounding with another one."""
    from gear_rig.recording import load_run

    original = tmp_path / "ramp.mcap"
    gear_rig("simulate", "--scenario", SCENARIOS / "speed_ramp.yaml", "--duration", "0.8", "--sample-rate", FS,
             "--seed", "7", "--out", original)
    again_mcap, again_npz = tmp_path / "again.mcap", tmp_path / "again.npz"
    gear_rig("simulate", "--from", original, "--out", again_mcap)
    gear_rig("simulate", "--from", original, "--block", "333", "--out", again_npz)
    a, b = load_run(original), load_run(again_mcap)
    c = np.load(again_npz)["data"]
    assert a.samples.shape == b.samples.shape == c.shape
    assert np.array_equal(a.samples, b.samples)
    scale = np.max(np.abs(a.samples), axis=0) + 1e-300
    assert np.max(np.abs(a.samples - c) / scale) < 1e-9


@pytest.mark.parametrize("extra, message", [
    (["--seed", "3"], "--from takes everything from the recording; drop --seed"),
    (["--scenario", "x.yaml"], "drop --scenario"),
])
def test_from_recording_refuses_conflicting_options(runs, tmp_path, extra, message):
    proc = gear_rig("simulate", "--from", runs["a.mcap"], *extra, "--out", tmp_path / "x.npz", check=False)
    assert proc.returncode == 2 and message in proc.stderr


def test_from_recording_without_engine_settings_is_refused(tmp_path):
    from gear_rig.recording import McapRecorder

    old = tmp_path / "old.mcap"
    with McapRecorder(old) as rec:
        rec.add_rig_metadata(config_yaml="name: x", parameters_json="{}", seed=0)
    proc = gear_rig("simulate", "--from", old, "--out", tmp_path / "x.npz", check=False)
    assert proc.returncode == 2 and "carries no engine settings" in proc.stderr


def test_repair_command_finishes_a_truncated_recording(runs, tmp_path):
    """A recording cut mid-file (as by SIGKILL) becomes a finished file that the independent reader opens."""
    from rosbags.highlevel import AnyReader

    from gear_rig.recording import is_finished, load_run

    data = Path(runs["a.mcap"]).read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:int(0.6 * len(data))])
    fixed = tmp_path / "fixed.mcap"
    proc = gear_rig("repair", cut, fixed)
    assert "message(s) recovered" in proc.stdout
    assert not is_finished(cut) and is_finished(fixed)
    recovered = load_run(fixed)
    assert 0 < len(recovered.time_s) < len(load_run(runs["a.mcap"]).time_s) and not recovered.gaps
    with AnyReader([fixed]) as reader:
        assert "/gear_rig/vibration" in {c.topic for c in reader.connections}
    same = gear_rig("repair", cut, cut, check=False)
    assert same.returncode == 2 and "destination other than the source" in same.stderr
