"""The sim node over real DDS (scripts/test.sh runs the tests in a loopback-only network namespace; docs/ros.md).

The node runs in-process (its own loop thread steps the engine; an executor thread serves its callbacks)
next to a probe node that commands it and collects what it publishes. Most tests run with realtime:=false;
the real-time test runs the node as a separate process, as `ros2 run` does. The engine is the
real gear_rig.engine once it exists, else the fake of ros_helpers (same API).
"""

from __future__ import annotations

import itertools
import json
import math
import re
import subprocess
import sys
import threading
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from rclpy.parameter import Parameter  # noqa: E402

from gear_rig.model.assembly import assemble  # noqa: E402
from gear_rig.model.config_load import load_config  # noqa: E402
from gear_rig.ros import params as sim_params  # noqa: E402
from gear_rig.ros.pacing import Pacer  # noqa: E402

import rigs  # noqa: E402
import ros_helpers as rh  # noqa: E402

API = rh.engine_api()
FS = 25_000.0  # above twice the default sensors' 10 kHz anti-alias corner
SPEED = 150.0  # rad/s
TORQUE = 300.0  # N m: the loaded TE then dominates the 1x unbalance response
# `gear-rig sim` as gear_rig.cli registers it (its register() on a bare parser, so the test does not depend
# on the subcommand list).
CLI = ("import argparse, sys; from gear_rig.cli import sim; p = argparse.ArgumentParser(); "
       "sim.register(p.add_subparsers()); a = p.parse_args(sys.argv[1:]); sys.exit(a.func(a))")
TOOTH_DEFECT = {"tooth_defects": [{"gear": "gear1", "tooth": 3, "severity": 0.5, "kind": "chip"}]}


# -- pacing, without ROS ----------------------------------------------------------------------------------------
class FakeClock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


class SteppingEvent(threading.Event):
    """An Event whose wait() advances the fake clock instead of sleeping."""

    def __init__(self, clock: FakeClock) -> None:
        super().__init__()
        self.clock = clock

    def wait(self, timeout=None) -> bool:
        self.clock.t += timeout
        return self.is_set()


def test_pacer_has_absolute_deadlines_and_counts_late_blocks():
    clock = FakeClock()
    pacer = Pacer(0.01, max_lag_s=0.5, stop=SteppingEvent(clock), clock=clock)
    pacer.start()
    due = []
    for k in range(10):
        clock.t += 0.003 if k != 4 else 0.025  # block 4 takes 2.5 block durations
        pacer.block_ready()
        assert pacer.wait_due()
        due.append(clock.t)
    assert pacer.stats.late_blocks == 3  # block 4 and the catch-up blocks 5 and 6
    assert pacer.stats.reanchors == 0
    assert due[-1] == pytest.approx(100.0 + 10 * 0.01, abs=1e-9)  # back on the original schedule: no drift


def test_pacer_reanchors_after_a_stall_and_counts_it():
    clock = FakeClock()
    pacer = Pacer(0.01, max_lag_s=0.5, stop=SteppingEvent(clock), clock=clock)
    pacer.start()
    clock.t += 2.0
    assert pacer.block_ready()
    pacer.wait_due()
    assert pacer.stats.reanchors == 1
    clock.t += 0.001
    assert not pacer.block_ready()


def test_late_block_warner_warns_at_the_first_late_block_then_at_most_every_period():
    from gear_rig.ros.pacing import LateBlockWarner

    clock = FakeClock()
    warner = LateBlockWarner(5.0, clock)
    warner.start(0.0)
    messages = []
    for k in range(1000):  # 10 ms blocks that take 20 ms each: real-time factor 0.5, every block later
        clock.t += 0.02
        messages.append((clock.t - 100.0, warner.block(0.01 * (k + 1), 0.01 * (k + 1))))
    warned = [(t, m) for t, m in messages if m]
    times = [t for t, _ in warned]
    assert times[0] == pytest.approx(0.02) and len(warned) == 4
    assert all(5.0 - 1e-9 <= b - a <= 5.05 for a, b in itertools.pairwise(times))  # once per 5 s, no more
    assert warned[0][1] == "falling behind real time: 1 late block(s) just now, up to 10 ms late"
    assert re.search(r"25\d late block\(s\) in the last 5\.0 s, up to \d+ ms late; real-time factor 0\.50$",
                     warned[1][1]), warned[1][1]
    after = []
    for k in range(2000):  # on time again for 20 s
        clock.t += 0.01
        after.append(warner.block(0.0, 10.0 + 0.01 * k))
    assert sum(m is not None for m in after[:600]) == 1  # the late blocks since the last warning are told once
    assert all(m is None for m in after[600:])  # then silence


# -- parameters, without ROS ------------------------------------------------------------------------------------
@pytest.mark.parametrize(("name", "value", "match"), [
    ("faults", "{tooth_defects: [", "not valid YAML"),
    ("faults", "[1, 2]", "must be a mapping"),
    ("faults", 3, "must be a string"),
    ("max_speed_rad_s", -1.0, "finite number in (0, 10000]"),
    ("max_speed_rad_s", 1e308, "finite number in (0, 10000]"),
    ("max_torque_n_m", math.nan, "finite number in (0, 1e+08]"),
    ("sample_rate_hz", 1.0, "cannot be changed"),
])
def test_live_parameter_check_gives_reasons(name, value, match):
    assert match in sim_params.check_live_parameter(name, value)


# -- the node over DDS ------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def rig_file(tmp_path_factory) -> Path:
    """The default rig with a mesh-stiffness fluctuation and no geometric TE, so torque drives the mesh tones
    (the default rig's 1 um geometric TE and the loaded TE nearly cancel at about 500 N m)."""

    def loaded(d):
        for mesh in d["meshes"]:
            mesh["stiffness_ratio_pp"] = 0.2
            mesh["mesh_model"] = "linear"     # the loaded-TE stand-in of the seed's linear mesh
            mesh["transmission_error"] = []  # no geometric TE: the mesh tones come from the load alone

    path = tmp_path_factory.mktemp("rig") / "loaded_rig.yaml"
    path.write_text(rigs.to_yaml(rigs.mutated(loaded)), encoding="utf-8")
    return path


@contextmanager
def running_sim(rig_file: Path, api=API, **overrides):
    from gear_rig.ros.sim_node import SimNode

    values = {"config": str(rig_file), "sample_rate_hz": FS, "realtime": False, "block_duration_s": 0.01,
              "diagnostics_period_s": 0.2, **overrides}
    node = SimNode(engine_api=api, parameter_overrides=[Parameter(k, value=v) for k, v in values.items()])
    with rh.probed(node) as probe:
        yield node, probe


def channel(probe: rh.Probe, name: str) -> int:
    from gear_rig.recording.vibration import parse_channels_label

    return parse_channels_label(probe.label)[0].index(name)


def settled_samples(probe: rh.Probe, speed: float, seconds: float = 0.4, timeout_s: float = 30.0) -> np.ndarray:
    """`seconds` of samples received after shaft1's speed settled within 0.2 % of `speed`."""

    def enough(p) -> bool:
        if not p.blocks:
            return False
        col = channel(p, "shaft1.speed")
        ok = [abs(d[:, col] - speed).max() < 2e-3 * abs(speed) for _, d in p.blocks]
        if not ok[-1]:
            return False
        first = len(ok) - ok[::-1].index(False) if False in ok else 0
        return sum(d.shape[0] for _, d in p.blocks[first:]) >= seconds * FS

    probe.wait_for(enough, timeout_s, f"{seconds} s of samples at {speed} rad/s")
    with probe.lock:
        col = channel(probe, "shaft1.speed")
        blocks = [d for _, d in probe.blocks]
    ok = [abs(d[:, col] - speed).max() < 2e-3 * abs(speed) for d in blocks]
    first = len(ok) - ok[::-1].index(False) if False in ok else 0
    data = np.concatenate(blocks[first:])
    return data[-int(seconds * FS):]


def mesh_frequencies_hz(model, speed: float) -> list[float]:
    return [model.mesh_frequency_hz(k, speed) for k in range(len(model.train.meshes))]


def spectrum(data: np.ndarray, col: int):
    return rh.amplitude_spectrum(data[:, col], FS)


def assert_gapless(probe: rh.Probe) -> None:
    with probe.lock:
        times = np.concatenate([d[:, 0] for _, d in probe.blocks])
    steps = np.diff(times)
    assert np.allclose(steps, 1.0 / FS, rtol=1e-6), f"{np.sum(~np.isclose(steps, 1 / FS))} gaps in the block stream"


def test_speed_command_sets_mesh_frequency_peak_and_blocks_are_gapless(ros, rig_file):
    model = assemble(load_config(rig_file))
    with running_sim(rig_file) as (node, probe):
        probe.command(speed=SPEED, torque=TORQUE)
        data = settled_samples(probe, SPEED)
        col = channel(probe, "acc_b1a.y")
        freqs, spec = spectrum(data, col)
        peak = rh.peak_frequency(freqs, spec)
        assert min(abs(peak - f) for f in mesh_frequencies_hz(model, SPEED)) < 3.0, (peak, mesh_frequencies_hz(
            model, SPEED))

        probe.command(speed=2 * SPEED)
        data = settled_samples(probe, 2 * SPEED)
        freqs, spec = spectrum(data, col)
        peak2 = rh.peak_frequency(freqs, spec)
        assert min(abs(peak2 - f) for f in mesh_frequencies_hz(model, 2 * SPEED)) < 3.0
        # the mesh lines moved with the speed (which one is strongest at the housing depends on its resonances)
        for f_mesh in mesh_frequencies_hz(model, 2 * SPEED):
            band = (freqs > f_mesh - 3.0) & (freqs < f_mesh + 3.0)
            assert spec[band].max() > 10 * np.median(spec[(freqs > 100.0) & (freqs < 5000.0)]), f_mesh
        assert_gapless(probe)
        labels = probe.label.split(",")
        assert labels[0] == "time[s]"
        assert len(probe.blocks[0][1]) == node.block_samples


def test_larger_torque_raises_mesh_frequency_amplitude(ros, rig_file):
    model = assemble(load_config(rig_file))
    f_mesh = mesh_frequencies_hz(model, SPEED)
    with running_sim(rig_file, initial_speed_rad_s=SPEED, initial_torque_n_m=10.0) as (_, probe):
        low = settled_samples(probe, SPEED)
        n_before = probe.n_blocks()
        probe.command(torque=500.0)
        probe.wait_for(lambda p: len(p.blocks) > n_before + 60, what="blocks after the torque step")
        high = probe.samples_since(n_before + 20)[-int(0.4 * FS):]
        col = channel(probe, "acc_b1a.y")
        a_low = max(rh.amplitude_at(*spectrum(low, col), f) for f in f_mesh)
        a_high = max(rh.amplitude_at(*spectrum(high, col), f) for f in f_mesh)
        assert a_high > 1.5 * a_low, (a_low, a_high)

        # The typed topics carry the same samples, stamped with simulated time, and the shaft torques.
        probe.wait_for(lambda p: p.joints and p.joints[-1].effort[p.joints[-1].name.index("shaft3")] == 500.0,
                       what="joint_states with the new load torque")
        with probe.lock:
            imu = probe.imu[-5]
        stamp_s = imu.header.stamp.sec + 1e-9 * imu.header.stamp.nanosec
        # the best-effort typed topics can run ahead of the reliable block stream: wait for its block
        probe.wait_for(lambda p: p.blocks and p.blocks[-1][1][-1, 0] >= stamp_s, what="the block of that Imu")
        with probe.lock:
            rows = np.concatenate([d for _, d in probe.blocks])
        assert rows[0, 0] == 0.0  # every block from the first on (keep-all)
        k = int(np.argmin(np.abs(rows[:, 0] - stamp_s)))
        assert rows[k, 0] == pytest.approx(stamp_s, abs=1e-9)
        # the typed topics are the anti-alias filtered stream at that sample (gear_rig/ros/decimate.py)
        from gear_rig.ros.decimate import Decimator

        cols = [channel(probe, f"acc_b1a.{a}") for a in "xyz"]
        every = round(FS / 50.0)
        _, filtered = Decimator(FS, every, 3).process(rows[:k + 1, cols], 0)
        assert k % every == 0
        assert [imu.linear_acceleration.x, imu.linear_acceleration.y, imu.linear_acceleration.z] == pytest.approx(
            list(filtered[-1]), rel=1e-9, abs=1e-12)


def test_bad_commands_are_refused_and_counted_and_the_rig_keeps_running(ros, rig_file):
    with running_sim(rig_file, initial_speed_rad_s=SPEED, max_speed_rad_s=500.0) as (node, probe):
        settled_samples(probe, SPEED, seconds=0.05)
        for bad in (math.nan, math.inf, -math.inf, 501.0):
            probe.command(speed=bad)
        probe.command(torque=math.nan)
        probe.command(torque=1e9)
        probe.wait_for(lambda p: sum(node.refused.values()) == 6, what="6 refused commands")
        assert node.refused == {"speed": 4, "torque": 2}
        n_before = probe.n_blocks()
        probe.wait_for(lambda p: len(p.blocks) > n_before + 20, what="blocks after bad commands")
        data = probe.samples_since(n_before)
        assert np.allclose(data[:, channel(probe, "shaft1.speed")], SPEED, rtol=2e-3)  # kept the last valid one

        def reported(p) -> bool:
            for arr in p.diagnostics:
                values = {kv.key: kv.value for kv in arr.status[0].values}
                if values.get("refused_speed_commands") == "4" and values.get("refused_torque_commands") == "2":
                    return True
            return False

        probe.wait_for(reported, what="refused commands on /diagnostics")


def _set(probe: rh.Probe, **values):
    """Set parameters through the node's set_parameters service (as `ros2 param set` does)."""
    from rclpy.parameter_client import AsyncParameterClient

    client = AsyncParameterClient(probe.node, "/gear_rig/sim")
    assert client.wait_for_services(timeout_sec=10.0)
    future = client.set_parameters([Parameter(k, value=v) for k, v in values.items()])
    end = time.monotonic() + 10.0
    while not future.done() and time.monotonic() < end:
        time.sleep(0.01)
    assert future.done(), "set_parameters timed out"
    return future.result().results


@pytest.mark.parametrize(("values", "reason"), [
    ({"faults": "{tooth_defects: ["}, "not valid YAML"),
    ({"faults": json.dumps({"tooth_defects": [{"gear": "no_such_gear", "tooth": 1, "severity": 0.5}]})},
     "no_such_gear"),
    ({"faults": json.dumps({"broken_shaft": []})}, "broken_shaft"),
    ({"max_speed_rad_s": -5.0}, "max_speed_rad_s out of range Min: 0.0, Max: 10000.0"),  # the descriptor's range
    ({"sample_rate_hz": 10.0}, "read-only"),
])
def test_bad_parameter_sets_are_refused_with_a_reason(ros, rig_file, values, reason):
    with running_sim(rig_file) as (node, probe):
        before = node.engine.faults
        (result,) = _set(probe, **values)
        assert not result.successful
        assert reason in result.reason
        assert node.engine.faults is before
        n = probe.n_blocks()
        probe.wait_for(lambda p: len(p.blocks) > n + 5, what="blocks after the refused set")


def test_tooth_defect_by_parameter_publishes_fault_state_and_adds_sidebands(ros, rig_file):
    model = assemble(load_config(rig_file))
    f_shaft = SPEED / (2 * math.pi)
    f_mesh = model.mesh_frequency_hz(0, SPEED)  # mesh12, driven by gear1
    with running_sim(rig_file, initial_speed_rad_s=SPEED, initial_torque_n_m=TORQUE) as (node, probe):
        probe.wait_for(lambda p: p.fault_states, what="the latched initial fault state")
        assert json.loads(probe.fault_states[0])["faults"] == API.Faults.from_dict({}).to_dict()
        healthy = settled_samples(probe, SPEED, seconds=1.0)

        (result,) = _set(probe, faults=json.dumps(TOOTH_DEFECT))
        assert result.successful, result.reason
        probe.wait_for(lambda p: len(p.fault_states) >= 2, what="the new fault state")
        state = json.loads(probe.fault_states[-1])
        # the label carries the fault's physical size (resolved against the rig)
        assert state["faults"] == API.Faults.from_dict(TOOTH_DEFECT).resolved(model).to_dict()
        onset = state["sample_index"]
        probe.wait_for(lambda p: p.blocks and p.blocks[-1][0] * FS > onset + 1.1 * FS, what="1 s after the onset")
        with probe.lock:
            faulty = np.concatenate([d for _, d in probe.blocks if d[0, 0] * FS >= onset])[:int(FS)]
        col = channel(probe, "acc_b1a.y")
        for side in (f_mesh - f_shaft, f_mesh + f_shaft):
            a_healthy = rh.amplitude_at(*spectrum(healthy, col), side, 1.0)
            a_faulty = rh.amplitude_at(*spectrum(faulty, col), side, 1.0)
            assert a_faulty > 3.0 * a_healthy, (side, a_healthy, a_faulty)


def test_node_gives_the_same_samples_as_the_engine_offline(ros, rig_file):
    model = assemble(load_config(rig_file))
    with running_sim(rig_file, initial_speed_rad_s=SPEED, initial_torque_n_m=30.0, seed=7) as (node, probe):
        probe.wait_for(lambda p: len(p.blocks) >= 10, what="10 blocks")
        with probe.lock:
            received = list(probe.blocks[:10])
        settings = node.engine_settings
    engine = API.Engine(model, settings, seed=7)
    n = received[0][1].shape[0]
    offline = {}
    last = round(received[-1][0] * FS)
    while engine.sample_index <= last:
        block = engine.step(n)
        offline[block.start_index] = block.data.copy()
    for t0, data in received:
        np.testing.assert_allclose(data, offline[round(t0 * FS)], rtol=1e-12, atol=0.0)


def test_the_node_on_its_built_in_cm_gearbox_gives_the_engines_samples(ros):
    """The built-in rig varies per instance and run seed (docs/variability.md): the node's samples are still the
    engine's offline, for the same seeds."""
    from gear_rig.resources import default_config_path

    model = assemble(load_config(default_config_path()))
    with running_sim(Path(""), config="", initial_speed_rad_s=SPEED, initial_torque_n_m=30.0, seed=5,
                     instance_seed=2) as (node, probe):
        probe.wait_for(lambda p: len(p.blocks) >= 6, what="6 blocks")
        with probe.lock:
            received = list(probe.blocks[:6])
        settings = node.engine_settings
    assert node.model.config.name == "cm_rig" and settings.instance_seed == 2
    engine = API.Engine(model, settings, seed=5)
    n = received[0][1].shape[0]
    offline = {}
    while engine.sample_index <= round(received[-1][0] * FS):
        block = engine.step(n)
        offline[block.start_index] = block.data.copy()
    for t0, data in received:
        np.testing.assert_allclose(data, offline[round(t0 * FS)], rtol=1e-12, atol=0.0)


@pytest.mark.skipif(not rh.real_engine_available(), reason="a node process needs gear_rig.engine")
def test_realtime_blocks_are_paced_by_the_wall_clock(ros, rig_file):
    cmd = [sys.executable, "-m", "gear_rig.ros.sim_node", "--ros-args", "-p", "realtime:=true",
           "-p", f"sample_rate_hz:={FS}", "-p", "block_duration_s:=0.02", "-p", f"config:={rig_file}",
           "-p", f"initial_speed_rad_s:={SPEED}", "-p", "diagnostics_period_s:=0.5", "-p", "duration_s:=30.0"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        with rh.spinning() as executor:
            probe = rh.Probe(executor)
            try:
                probe.wait_for(lambda p: len(p.blocks) >= 10, 30.0, "10 blocks")
                start_wall, start_blocks = time.monotonic(), probe.n_blocks()
                time.sleep(2.0)
                rate = (probe.n_blocks() - start_blocks) / (time.monotonic() - start_wall)
                # Paced, whatever the machine's load: 50 blocks/s. A node behind by up to max_lag_s (1 s) may
                # catch up inside the 2 s window (at most 75/s); more would be a node that ignores the clock. Less
                # than half real time is an order of magnitude slower than the engine runs here.
                assert 25.0 < rate < 100.0, rate
                assert_gapless(probe)

                def diag(p) -> dict | None:
                    for arr in reversed(p.diagnostics):
                        values = {kv.key: kv.value for kv in arr.status[0].values}
                        if int(values["blocks_published"]) > 60:
                            return values
                    return None

                probe.wait_for(lambda p: diag(p) is not None, what="diagnostics")
                values = diag(probe)
                # Over one diagnostics period (0.5 s) a node catching up on 1 s of lag shows up to 3; an order of
                # magnitude, not a figure that a loaded machine misses.
                assert 0.3 < float(values["real_time_factor"]) < 3.0, values
                # A loaded machine may be late now and then: it is counted and reported (checked below), not hidden.
                late_blocks = int(values["late_blocks"])
                assert 0 <= late_blocks <= int(values["blocks_published"]), values
                # Stamps follow the wall clock in real time: a block goes out when its end is due, so no stamp is
                # ahead of the wall clock; the accelerometer's orientation is unknown.
                probe.wait_for(lambda p: p.imu, what="an Imu message")
                imu = probe.imu[-1]
                lag_s = time.time() - (imu.header.stamp.sec + 1e-9 * imu.header.stamp.nanosec)
                assert -0.05 < lag_s < 10.0, lag_s
                assert imu.orientation_covariance[0] == -1.0
                assert imu.angular_velocity_covariance[0] == -1.0
                # The fault state is latched for late joiners.
                probe.wait_for(lambda p: p.fault_states, what="the latched fault state")
            finally:
                probe.node.destroy_node()
    finally:
        proc.terminate()
        out, _ = proc.communicate(timeout=20)
    assert proc.returncode in (0, -15), out
    assert not late_blocks or "falling behind real time" in out, out


def test_startup_parameter_errors_exit_with_status_2():
    cmd = [sys.executable, "-m", "gear_rig.ros.sim_node", "--ros-args", "-p", "sample_rate_hz:=-5.0"]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert result.returncode == 2, result.stderr
    assert "sample_rate_hz must be a finite number in [1000, 1e+06], got -5.0" in result.stderr + result.stdout


@pytest.mark.skipif(not rh.real_engine_available(), reason="needs gear_rig.engine")
@pytest.mark.parametrize("entry", [["-m", "gear_rig.ros.sim_node"], ["-c", CLI, "sim"]])
def test_sim_runs_for_duration_and_exits(entry, rig_file):
    cmd = [sys.executable, *entry, "--ros-args", "-p", "realtime:=false", "-p", "duration_s:=0.2",
           "-p", f"sample_rate_hz:={FS}", "-p", f"config:={rig_file}"]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr


def test_record_parameter_writes_every_published_message_and_command(ros, rig_file, tmp_path):
    from gear_rig.recording import read_messages

    path = tmp_path / "run.mcap"
    with running_sim(rig_file, initial_speed_rad_s=SPEED, record=str(path)) as (node, probe):
        probe.command(torque=20.0)
        probe.command(speed=math.nan)  # refused, and still recorded
        probe.wait_for(lambda p: node.refused["speed"] == 1 and node.accepted["torque"] == 1, what="commands")
        probe.wait_for(lambda p: len(p.blocks) > 20, what="blocks")
        published = node.blocks_published
    topics: dict[str, int] = {}
    vibration = []
    for topic, _, _, msg in read_messages(path):
        topics[topic] = topics.get(topic, 0) + 1
        if topic == "/gear_rig/vibration":
            vibration.append(msg.data[0])
    assert topics["/gear_rig/cmd/torque"] == 1 and topics["/gear_rig/cmd/speed"] == 1
    assert topics["/gear_rig/fault_state"] >= 1 and topics["/clock"] >= published - 1
    assert {"/gear_rig/joint_states", "/gear_rig/imu/acc_b1a", "/diagnostics"} <= set(topics)
    assert len(vibration) >= published
    assert np.allclose(np.diff(vibration), node.block_samples / FS)  # every block, in order


SCENARIO = """
name: steps
events:
  - {time_s: 0.0, speed_rad_s: 150.0}
  - {time_s: 0.1013, torque_n_m: 200.0}
  - {time_s: 0.2, faults: {tooth_defects: [{gear: gear1, tooth: 3, severity: 0.4, kind: crack}]}}
  - {time_s: 0.25, speed_rad_s: 250.0, ramp_s: 0.1}
"""


@pytest.mark.skipif(not rh.real_engine_available(), reason="scenarios need gear_rig.engine")
def settings_channels(settings, rig_file: Path) -> tuple:
    return API.Engine(assemble(load_config(rig_file)), settings, seed=0).channels


def test_scenario_gives_the_same_samples_and_fault_labels_as_gear_rig_simulate(ros, rig_file, tmp_path):
    path = tmp_path / "steps.yaml"
    path.write_text(SCENARIO, encoding="utf-8")
    with running_sim(rig_file, scenario=str(path), duration_s=0.5, seed=11, wait_for_subscribers=1) as (node, probe):
        probe.wait_for(lambda p: node.finished.done(), what="the end of the scenario")
        probe.wait_for(lambda p: len(p.blocks) == node.blocks_published, what="every block")
        probe.wait_for(lambda p: len(p.fault_states) == 2, what="two fault states")
        received = np.concatenate([d for _, d in probe.blocks])
        settings = node.engine_settings
        states = [json.loads(s) for s in probe.fault_states]
    assert settings.initial_speed_rad_s == 150.0  # the scenario's un-ramped t = 0 command, as gear-rig simulate
    out = tmp_path / "offline.npz"
    cmd = [sys.executable, "-c", "import sys; from gear_rig.cli import main; sys.exit(main(sys.argv[1:]))",
           "simulate", str(rig_file), "--scenario", str(path), "--duration", "0.5", "--sample-rate", str(FS),
           "--seed", "11", "--block", "333", "--out", str(out)]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    offline = np.load(out)["data"]
    assert received.shape == offline.shape == (round(0.5 * FS), len(settings_channels(settings, rig_file)))
    # the node's blocks are regrouped scenario parts, `simulate` steps in other sizes: equal to rounding
    scale = np.max(np.abs(offline), axis=0) + 1e-300
    assert np.max(np.abs(received - offline) / scale) < 1e-8
    assert states[1]["sample_index"] == round(0.2 * FS)
    assert states[1]["faults"]["tooth_defects"][0]["severity"] == pytest.approx(0.4)


def test_unwritable_record_path_keeps_the_rig_running_and_says_so(ros, rig_file, tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a directory")
    with running_sim(rig_file, initial_speed_rad_s=SPEED, record=str(blocker / "run.mcap")) as (node, probe):
        probe.wait_for(lambda p: len(p.blocks) > 10, what="blocks without a recording")

        def not_recording(p) -> bool:
            for arr in p.diagnostics:
                status = arr.status[0]
                values = {kv.key: kv.value for kv in status.values}
                if "NOT RECORDING" in status.message and str(blocker) in values.get("recording_problem", ""):
                    return values.get("recording") == ""
            return False

        probe.wait_for(not_recording, what="'NOT RECORDING' on /diagnostics")
        assert node.recorder is None


def test_record_into_a_directory_names_the_file_by_date(ros, rig_file, tmp_path):
    from gear_rig.recording import load_run

    with running_sim(rig_file, initial_speed_rad_s=SPEED, record=str(tmp_path) + "/") as (node, probe):
        probe.wait_for(lambda p: len(p.blocks) > 10, what="blocks")
        path = node.recorder.path
    assert path.parent == tmp_path and path.name.startswith("gear_rig_") and path.suffix == ".mcap"
    run = load_run(path)
    assert not run.gaps and len(run.time_s) >= 10 * node.block_samples


@pytest.mark.parametrize("signal_name", ["SIGINT", "SIGTERM", "SIGKILL"])
def test_recording_survives_the_node_being_stopped(signal_name, rig_file, tmp_path):
    """SIGINT/SIGTERM leave a finished file; SIGKILL leaves one whose complete chunks read back gapless."""
    import signal

    from gear_rig.recording import is_finished, load_run, repair

    path = tmp_path / "run.mcap"
    cmd = [sys.executable, "-m", "gear_rig.ros.sim_node", "--ros-args", "-p", "realtime:=true",
           "-p", f"sample_rate_hz:={FS}", "-p", f"config:={rig_file}", "-p", f"record:={path}",
           "-p", f"initial_speed_rad_s:={SPEED}"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and (not path.exists() or path.stat().st_size < 3_000_000):
            time.sleep(0.1)
        assert path.exists() and path.stat().st_size >= 3_000_000, "the node did not record"
        proc.send_signal(getattr(signal, signal_name))
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    if signal_name == "SIGKILL":
        assert not is_finished(path)
        repaired = tmp_path / "repaired.mcap"
        repair(path, repaired)
        assert is_finished(repaired)
        path = repaired
    else:
        output = proc.stdout.read() if proc.stdout else ""
        assert proc.returncode == 0, output
        # The loop thread stops before the ROS context goes: no "Failed to publish: publisher's context is invalid".
        assert "ERROR" not in output and "context is invalid" not in output and "Traceback" not in output, output
        assert is_finished(path)
    run = load_run(path)
    assert not run.gaps and len(run.time_s) >= FS * 0.25  # 3 MB of file hold well over 0.25 s
    assert np.allclose(np.diff(run.time_s), 1 / FS)


def test_simulate_from_a_node_recording_reproduces_it_sample_for_sample(ros, rig_file, tmp_path):
    """Commands and a fault set while the node runs act at block boundaries that depend on timing; the recording
    logs where each was applied, so `gear-rig simulate --from` gives the very same samples."""
    from gear_rig.recording import load_run

    path = tmp_path / "live.mcap"
    with running_sim(rig_file, initial_speed_rad_s=SPEED, record=str(path), seed=5) as (node, probe):
        probe.wait_for(lambda p: len(p.blocks) > 5, what="blocks")
        probe.command(torque=150.0)
        probe.wait_for(lambda p: node.accepted["torque"] == 1, what="torque command")
        probe.command(speed=200.0)
        probe.wait_for(lambda p: node.accepted["speed"] == 1, what="speed command")
        assert all(r.successful for r in _set(probe, faults=json.dumps(TOOTH_DEFECT)))
        # its tooth tables come from the worker process: the very samples of the engine's own tables
        probe.wait_for(lambda p: len(p.fault_states) >= 2, 120.0, "the fault applied")
        n = probe.n_blocks()
        probe.wait_for(lambda p: len(p.blocks) > n + 10, what="blocks after the fault")
    again = tmp_path / "again.npz"
    proc = subprocess.run([sys.executable, "-m", "gear_rig.cli", "simulate", "--from", str(path), "--out", str(again)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    recorded = load_run(path)
    assert not recorded.gaps
    assert np.array_equal(np.load(again)["data"], recorded.samples)


# -- issue 13 items 5-10 ----------------------------------------------------------------------------------------
class SlowEngine(rh.Engine):
    """The fake engine taking 1.5 block durations per block: a machine that cannot keep up."""

    def step(self, n: int):
        time.sleep(1.5 * n / self.fs)
        return super().step(n)


def test_falling_behind_real_time_is_warned_on_the_log_and_on_diagnostics(ros, rig_file, capfd):
    import types

    from diagnostic_msgs.msg import DiagnosticStatus

    api = types.SimpleNamespace(**{**vars(rh.FAKE_ENGINE), "Engine": SlowEngine})
    with running_sim(rig_file, api=api, realtime=True, diagnostics_period_s=0.5) as (node, probe):
        def warned(p) -> bool:
            return any("late block(s) in the last period" in a.status[0].message for a in p.diagnostics)

        probe.wait_for(warned, 10.0, "a WARN status about late blocks")
        start = time.monotonic()
        probe.wait_for(lambda p: time.monotonic() - start > 2.0, what="2 s more")
        with probe.lock:
            status = next(a.status[0] for a in reversed(probe.diagnostics) if "late" in a.status[0].message)
        message = status.message
        assert status.level == DiagnosticStatus.WARN
    err = capfd.readouterr().err
    warnings = [line for line in err.splitlines() if "falling behind real time" in line]
    # At most once every 5 s: the first late block, then nothing more in the ~3 s this test runs.
    assert len(warnings) == 1, err
    assert "falling behind real time: 1 late block(s) just now, up to " in warnings[0]  # the very first late block
    rtf = float(message.rsplit("real-time factor ", 1)[1].split()[0].rstrip(";"))
    # An engine that takes 1.5 block durations per block runs at 1 / 1.5 = 0.67 of real time at best; a loaded
    # machine makes it slower still (0.37 at a load of 16 on 2 cores), so only the upper side is sharp.
    assert 0.05 < rtf < 0.9, message
    assert "ms late" in message


def test_every_kind_of_refused_command_is_logged_at_most_once_a_second(ros, rig_file, capfd):
    with running_sim(rig_file, initial_speed_rad_s=SPEED) as (node, probe):
        settled_samples(probe, SPEED, seconds=0.05)
        probe.command(speed=math.nan)  # a refused speed just before ...
        probe.command(torque=5000.0)   # ... must not hide the refused torque
        probe.wait_for(lambda p: node.refused == {"speed": 1, "torque": 1}, what="two refusals")
        start = time.monotonic()
        for _ in range(8):  # within the keep-last depth of 10 of the command topics: none is dropped
            probe.command(speed=2e4)
        probe.wait_for(lambda p: node.refused["speed"] == 9, what="9 refused speeds")
        burst_s = time.monotonic() - start
        time.sleep(1.5)  # no further refusal comes: the held-back ones are logged with the next diagnostics
    err = capfd.readouterr().err
    lines = err.splitlines()
    speed_lines = [line for line in lines if "refused speed command" in line or "more speed command(s)" in line]
    torque_lines = [line for line in lines if "refused torque command" in line]
    assert len(torque_lines) == 1 and "5000.0" in torque_lines[0] and "max_torque_n_m" in torque_lines[0], err
    assert "refused speed command nan" in speed_lines[0], err
    mentioned = 1 + sum(int(m) for line in speed_lines for m in re.findall(r"(\d+) more", line))
    assert mentioned == node.refused["speed"] == 9, err  # every refusal is on the log, at most one line a second
    if burst_s < 0.9:  # the burst fell within one second of the first refusal: one line for all eight
        assert len(speed_lines) == 2, err
        assert "8 more speed command(s) refused since the last message (limit max_speed_rad_s = 1000)" in err


def test_waiting_for_subscribers_says_what_it_waits_for(ros, rig_file, capfd):
    with running_sim(rig_file, wait_for_subscribers=3) as (node, probe):
        time.sleep(0.5)
        assert node.blocks_published == 0
    err = capfd.readouterr().err
    assert re.search(r"waiting for 3 subscriber\(s\) on /gear_rig/vibration before simulating \(\d matched\)",
                     err), err


@pytest.mark.skipif(not rh.real_engine_available(), reason="scenarios need gear_rig.engine")
def test_scenario_commands_are_recorded_on_the_command_topics(ros, rig_file, tmp_path):
    """As `gear-rig simulate` does, a scenario's speed and torque commands are in the recording as cmd/speed and
    cmd/torque messages at the sample they act (so waveforms and `export --csv` show them)."""
    from gear_rig.engine.scenario.timetable import _actions
    from gear_rig.recording import load_run

    scenario = tmp_path / "steps.yaml"
    scenario.write_text(SCENARIO, encoding="utf-8")
    path = tmp_path / "run.mcap"
    with running_sim(rig_file, scenario=str(scenario), duration_s=0.5, record=str(path),
                     wait_for_subscribers=1) as (node, probe):
        probe.wait_for(lambda p: node.finished.done(), what="the end of the scenario")
        actions = _actions(node.scenario, FS, 150.0, 0.0)
    run = load_run(path)
    for kind in ("speed", "torque"):
        want = [(k / FS, v) for k, what, v in actions if what == kind]
        got = run.commands[f"/gear_rig/cmd/{kind}"]
        # a ramp is one command (the engine ramps the set-point itself): recorded as its target at its start
        want = [(t, v[0] if isinstance(v, list) else v) for t, v in want]
        assert len(want) > 0
        np.testing.assert_allclose(np.asarray(got, dtype=float), np.asarray(want), rtol=0, atol=1e-9)


def test_a_scenario_command_beyond_a_lowered_limit_is_refused_not_applied(ros, rig_file, tmp_path):
    """The start-up check sees the limits of the start; a limit lowered while running applies to the scenario too
    (real time: the step at 0.6 s comes well after the parameter set)."""
    scenario = tmp_path / "late_step.yaml"
    scenario.write_text("events:\n  - {time_s: 0.0, speed_rad_s: 100.0}\n  - {time_s: 0.6, speed_rad_s: 400.0}\n",
                        encoding="utf-8")
    with running_sim(rig_file, scenario=str(scenario), duration_s=0.8, wait_for_subscribers=1,
                     realtime=True) as (node, probe):
        (result,) = _set(probe, max_speed_rad_s=300.0)
        assert result.successful
        assert node.engine.time_s < 0.5, "the parameter set came too late to test anything"
        probe.wait_for(lambda p: node.finished.done(), what="the end of the scenario")
        applied = [v for _, kind, v in node.engine.actions if kind == "speed"]
    assert node.refused["speed"] == 1
    assert applied == [100.0]


def test_the_params_file_applies_under_a_namespace_remap(rig_file, tmp_path):
    """config/sim_params.yaml is keyed /**: so that `-r __ns:=/rig2` (or any node name) still reads it."""
    import yaml

    from gear_rig.resources import default_config_path

    shipped = default_config_path().parent / "sim_params.yaml"
    data = yaml.safe_load(shipped.read_text(encoding="utf-8"))
    assert list(data) == ["/**"]
    values = data["/**"]["ros__parameters"]
    values.update(realtime=False, duration_s=0.05, sample_rate_hz=FS, config=str(rig_file))
    params_file = tmp_path / "params.yaml"
    params_file.write_text(yaml.safe_dump(data), encoding="utf-8")
    cmd = [sys.executable, "-m", "gear_rig.ros.sim_node", "--ros-args", "--params-file", str(params_file),
           "-r", "__ns:=/rig2"]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=120)  # defaults would run for ever
    assert result.returncode == 0, result.stderr
    assert "[rig2.sim]" in result.stderr and f"at {FS:g} Hz" in result.stderr, result.stderr


def test_the_params_file_lists_every_parameter_with_its_default():
    import yaml

    from gear_rig.resources import default_config_path

    text = (default_config_path().parent / "sim_params.yaml").read_text(encoding="utf-8")
    values = yaml.safe_load(text)["/**"]["ros__parameters"]
    assert values == {name: spec.default for name, spec in sim_params.PARAMETERS.items()}


def test_a_motor_rig_publishes_its_encoders_and_joint_states_carries_their_measured_angle(ros):
    """config/motor_rig.yaml: the encoders' channels are in the vibration stream, and joint_states gives shaft1 the
    motor encoder's counted angle (multiples of its 1024-line pitch) and speed estimate, not the ideal ones."""
    rig = rigs.REPO_ROOT / "config" / "motor_rig.yaml"
    with running_sim(rig, initial_speed_rad_s=SPEED, initial_torque_n_m=100.0) as (_, probe):
        probe.wait_for(lambda p: len(p.joints) > 20 and len(p.blocks) > 20, what="joint_states and blocks")
        from gear_rig.recording.vibration import parse_channels_label
        names = parse_channels_label(probe.label)[0]
        assert {"enc_motor.angle", "enc_motor.speed", "tacho3.pulse", "motor.torque"} <= set(names)
        with probe.lock:
            joints = list(probe.joints[-10:])
    pitch = 2 * math.pi / 1024
    for msg in joints:
        i = msg.name.index("shaft1")
        counts = msg.position[i] / pitch
        assert abs(counts - round(counts)) < 1e-6                # a counted angle
        assert msg.velocity[i] == pytest.approx(SPEED, rel=0.02)  # the M/T estimate near the commanded speed
        shaft3 = msg.name.index("shaft3")                          # a 1/rev tacho does not replace its angle
        assert msg.position[shaft3] != 0.0
