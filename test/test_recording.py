"""MCAP recording: rosbag2 layout, independent readers (rosbags, mcap-ros2), crash recovery, errors.

No DDS: rclpy is imported only to serialize messages, never initialised.
"""

import json
import os
import signal
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml

from gear_rig.errors import RecordingError
from gear_rig.recording import (
    McapRecorder,
    is_finished,
    load_run,
    msgdefs,
    read_messages,
    read_metadata,
    repair,
    write_bag_metadata,
)
from gear_rig.recording.qos import BLOCK_STREAM_QOS, qos_profiles_yaml
from gear_rig.recording.vibration import channels_label, make_block_msg

FS_HZ, DURATION_S, BLOCK, NAMES = 5000, 2.0, 50, ["time", "gear1.x", "gear1.y", "acc1.x", "tach"]
UNITS = ["s", "m", "m", "m/s^2", "rad"]
N_SAMPLES = int(FS_HZ * DURATION_S)
VIB, SPEED, TORQUE, FAULT = ("/gear_rig/vibration", "/gear_rig/cmd/speed", "/gear_rig/cmd/torque",
                             "/gear_rig/fault_state")
TYPES = {VIB: "std_msgs/msg/Float64MultiArray", SPEED: "std_msgs/msg/Float64",
         TORQUE: "std_msgs/msg/Float64", FAULT: "std_msgs/msg/String"}
CONFIG_YAML = "shafts:\n  - name: input\n"


def synthetic_samples() -> np.ndarray:
    t = np.arange(N_SAMPLES) / FS_HZ
    rng = np.random.default_rng(7)
    return np.column_stack([t, *(np.sin(2 * np.pi * (k + 1) * 30 * t) for k in range(3)),
                            rng.standard_normal(N_SAMPLES)])


def write_recording(path, *, skip_block=None, chunk_size_bytes=32 * 1024, rig=True) -> np.ndarray:
    """2 s at 5 kHz in 50-sample blocks, 5 channels, plus commands and fault states."""
    from std_msgs.msg import Float64, String

    samples, label = synthetic_samples(), channels_label(NAMES, UNITS)
    with McapRecorder(path, chunk_size_bytes=chunk_size_bytes, qos_by_topic={VIB: BLOCK_STREAM_QOS}) as rec:
        if rig:
            rec.add_rig_metadata(config_yaml=CONFIG_YAML, seed=42,
                                 parameters_json=json.dumps({"sample_rate_hz": FS_HZ}))
        for k, start in enumerate(range(0, N_SAMPLES, BLOCK)):
            t_ns = round(start / FS_HZ * 1e9)
            if k == skip_block:
                continue
            rec.write(VIB, make_block_msg(samples[start:start + BLOCK], label), t_ns)
            if k % 40 == 0:
                rec.write(SPEED, Float64(data=10.0 * k), t_ns)
                rec.write(TORQUE, Float64(data=-2.0 * k), t_ns)
                rec.write(FAULT, String(data=json.dumps({"tooth_crack": k > 100})), t_ns)
    return samples


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    path = tmp_path_factory.mktemp("rec") / "run.mcap"
    return path, write_recording(path)


def _vibration_from(blocks) -> np.ndarray:
    return np.concatenate([np.asarray(b, dtype=float).reshape(-1, len(NAMES)) for b in blocks])


def test_rosbags_reads_bare_mcap(recording):
    from rosbags.highlevel import AnyReader

    path, samples = recording
    with AnyReader([path]) as reader:
        assert {c.topic: c.msgtype for c in reader.connections} == TYPES
        vib = [c for c in reader.connections if c.topic == VIB]
        blocks = [reader.deserialize(raw, c.msgtype).data for c, _, raw in reader.messages(vib)]
        assert reader.topics[SPEED].msgcount == N_SAMPLES // BLOCK // 40
    # Lossless binary round trip: exact equality is the right check here.
    np.testing.assert_array_equal(_vibration_from(blocks), samples)


def test_mcap_ros2_reads(recording):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        from mcap_ros2.reader import read_ros2_messages
    path, samples = recording
    seen, blocks = {}, []
    for m in read_ros2_messages(str(path)):
        seen[m.channel.topic] = m.schema.name
        if m.channel.topic == VIB:
            blocks.append(m.ros_msg.data)
    assert seen == TYPES
    np.testing.assert_array_equal(_vibration_from(blocks), samples)


def test_rosbag2_layout(recording):
    from mcap.reader import make_reader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    path, _ = recording
    with open(path, "rb") as f:
        reader = make_reader(f)
        header, summary = reader.get_header(), reader.get_summary()
    assert header.profile == "ros2" and header.library.startswith("gear_rig ")
    for channel in summary.channels.values():
        schema = summary.schemas[channel.schema_id]
        assert (schema.encoding, channel.message_encoding) == ("ros2msg", "cdr")
        assert set(channel.metadata) == {"offered_qos_profiles", "topic_type_hash"}
        qos = yaml.safe_load(channel.metadata["offered_qos_profiles"])
        assert qos[0]["reliability"] == "reliable"
        assert qos[0]["depth"] == (100 if channel.topic == VIB else 10)
        store = get_typestore(Stores.EMPTY)  # independent RIHS01 hash of the embedded schema text
        store.register(get_types_from_msg(schema.data.decode(), schema.name))
        assert channel.metadata["topic_type_hash"] == store.hash_rihs01(schema.name)
    text = read_metadata(path)["rosbag2"]["serialized_metadata"]
    bag = yaml.safe_load(text)
    # the writer's libyaml emitter gives the document PyYAML's pure-Python one gives
    assert text == yaml.dump(bag, Dumper=yaml.SafeDumper, sort_keys=False, default_flow_style=False)
    assert bag["version"] == 9 and bag["storage_identifier"] == "mcap"
    assert bag["message_count"] == sum(summary.statistics.channel_message_counts.values())
    assert summary.chunk_indexes and all(c.compression == "zstd" for c in summary.chunk_indexes)


def test_msgdef_text_is_rosbag2s():
    text = msgdefs.full_text("std_msgs/msg/Float64MultiArray")
    sep = "\n" + "=" * 80 + "\n"
    parts = text.split(sep)
    assert [p.splitlines()[0] for p in parts[1:]] == ["MSG: std_msgs/MultiArrayLayout",
                                                      "MSG: std_msgs/MultiArrayDimension"]
    assert parts[0] == (Path(msgdefs.package_share_dir("std_msgs")) / "msg/Float64MultiArray.msg").read_text()
    names = [line for line in msgdefs.full_text("diagnostic_msgs/msg/DiagnosticArray").splitlines()
             if line.startswith("MSG: ")]
    assert len(names) == len(set(names)) == 4  # Header once, though two types use it


def test_qos_yaml_is_yaml_cpp_dump():
    inf = "\n    sec: 9223372036\n    nsec: 854775807"
    assert qos_profiles_yaml([BLOCK_STREAM_QOS]) == (
        "- history: keep_last\n  depth: 100\n  reliability: reliable\n  durability: volatile\n"
        f"  deadline:{inf}\n  lifespan:{inf}\n  liveliness: automatic\n"
        f"  liveliness_lease_duration:{inf}\n  avoid_ros_namespace_conventions: false")


def test_load_run(recording):
    path, samples = recording
    run = load_run(path)
    assert run.samples.shape == (N_SAMPLES, len(NAMES)) and run.gaps == [] and not run.truncated
    np.testing.assert_array_equal(run.samples, samples)
    np.testing.assert_array_equal(run.time_s, samples[:, 0])
    assert (run.channel_names, run.channel_units) == (tuple(NAMES), tuple(UNITS))
    assert run.sample_rate_hz == pytest.approx(FS_HZ)
    assert run.commands[SPEED].shape == (5, 2) and run.commands[TORQUE][-1, 1] == pytest.approx(-320.0)
    np.testing.assert_allclose(run.commands[SPEED][:, 0], np.arange(0, 200, 40) * BLOCK / FS_HZ, atol=1e-9)
    assert [f["tooth_crack"] for _, f in run.fault_timeline] == [False, False, False, True, True]
    assert run.config_yaml == CONFIG_YAML and run.metadata["seed"] == "42"


def test_gap_is_reported(tmp_path):
    write_recording(tmp_path / "gap.mcap", skip_block=10)
    run = load_run(tmp_path / "gap.mcap")
    assert run.samples.shape[0] == N_SAMPLES - BLOCK
    assert len(run.gaps) == 1 and run.gaps[0].block_index == 10
    assert run.gaps[0].sample_index == 10 * BLOCK and run.gaps[0].missing_samples == pytest.approx(BLOCK)


def _messages_in_chunks_before(path: Path, cut: int) -> int:
    """Messages in the chunks that lie wholly before byte ``cut``, from the intact file's index."""
    from mcap.data_stream import ReadDataStream
    from mcap.reader import make_reader
    from mcap.records import Chunk, Message
    from mcap.stream_reader import breakup_chunk

    with open(path, "rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
        whole = [c for c in chunks if c.chunk_start_offset + c.chunk_length <= cut]
        assert 0 < len(whole) < len(chunks)
        total = 0
        for index in whole:
            f.seek(index.chunk_start_offset + 9)  # opcode + length
            records = breakup_chunk(Chunk.read(ReadDataStream(f)))
            total += sum(isinstance(r, Message) for r in records)
    return total


def test_truncated_file_yields_complete_chunks_and_repairs(recording, tmp_path):
    from rosbags.highlevel import AnyReader

    path, samples = recording
    data = path.read_bytes()
    cut = int(0.6 * len(data))
    (truncated := tmp_path / "cut.mcap").write_bytes(data[:cut])
    assert not is_finished(truncated)
    expected = _messages_in_chunks_before(path, cut)
    full = [(t, ns) for t, _, ns, _ in read_messages(path)]
    got = [(t, ns) for t, _, ns, _ in read_messages(truncated)]
    assert got == full[:expected]
    run = load_run(truncated)
    assert run.truncated and run.gaps == [] and 0.5 * N_SAMPLES < len(run.time_s) < 0.7 * N_SAMPLES
    np.testing.assert_array_equal(run.samples, samples[:len(run.time_s)])
    assert repair(truncated, tmp_path / "fixed.mcap") == expected
    assert is_finished(tmp_path / "fixed.mcap")
    with AnyReader([tmp_path / "fixed.mcap"]) as reader:
        assert reader.message_count == expected
    assert read_metadata(tmp_path / "fixed.mcap")["gear_rig"]["config_yaml"] == CONFIG_YAML


def _garbage(p):
    p.write_bytes(b"this is not an mcap file at all\n" * 10)


def _empty(p):
    p.write_bytes(b"")


def _header_cut(p):
    write_recording(p.with_suffix(".full"))
    p.write_bytes(p.with_suffix(".full").read_bytes()[:20])


def _not_rig(p):
    write_recording(p, rig=False)


@pytest.mark.parametrize("make, match", [
    (None, r"missing\.mcap does not exist"),
    (_garbage, r"bad\.mcap is not an MCAP file"),
    (_empty, r"bad\.mcap is empty"),
    (_header_cut, r"bad\.mcap is truncated .*nothing recoverable"),
    (_not_rig, r"bad\.mcap is not a gear_rig recording: no 'gear_rig' metadata record"),
])
def test_bad_files_raise_recording_error(tmp_path, make, match):
    path = tmp_path / ("missing.mcap" if make is None else "bad.mcap")
    if make is not None:
        make(path)
    for read in (lambda: read_messages(path), lambda: load_run(path)):
        with pytest.raises(RecordingError, match=match):
            read()


def test_create_errors_name_the_path():
    with pytest.raises(RecordingError, match=r"/proc/gear_rig_no") as info:
        McapRecorder("/proc/gear_rig_no/run.mcap")
    assert isinstance(info.value, OSError)
    with pytest.raises(RecordingError, match=r"/dev/full exists and is not a regular file: not replaced"):
        McapRecorder("/dev/full", overwrite=True)  # never unlinked, whoever runs the test
    assert Path("/dev/full").exists()


WRITE_FAILS = """
import resource, signal, sys
from gear_rig.errors import RecordingError
from gear_rig.recording import McapRecorder
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)           # a full disk, as far as write(2) is concerned
resource.setrlimit(resource.RLIMIT_FSIZE, (0, resource.getrlimit(resource.RLIMIT_FSIZE)[1]))
try:
    McapRecorder(sys.argv[1])
except RecordingError as exc:
    print(exc)
"""


def test_write_errors_name_the_path_and_byte(tmp_path):
    path = tmp_path / "big.mcap"
    out = subprocess.run([sys.executable, "-c", WRITE_FAILS, str(path)], capture_output=True, text=True, check=True)
    assert f"writing recording {path} failed at byte 0: File too large" in out.stdout


def test_close_twice_and_misuse(tmp_path):
    from std_msgs.msg import Float64, String

    rec = McapRecorder(tmp_path / "x.mcap", compression="lz4")
    rec.write(SPEED, Float64(data=1.0), 5)
    with pytest.raises(RecordingError, match=r"already carries std_msgs/msg/Float64"):
        rec.write(SPEED, String(data="x"), 6)
    rec.close()
    rec.close()
    assert rec.closed and is_finished(tmp_path / "x.mcap")
    with pytest.raises(RecordingError, match=r"x\.mcap is already closed"):
        rec.write(SPEED, Float64(data=1.0), 7)
    assert [m[2] for m in read_messages(tmp_path / "x.mcap", require_gear_rig=False)] == [5]


def test_bag_directory_metadata(recording, tmp_path):
    from rosbags.rosbag2 import Reader

    path, _ = recording
    bag = tmp_path / "bag"
    bag.mkdir()
    (bag / "run.mcap").write_bytes(path.read_bytes())
    write_bag_metadata(bag / "run.mcap")
    with Reader(bag) as reader:  # rosbags' rosbag2 *directory* reader (uses metadata.yaml)
        assert reader.message_count == sum(1 for _ in read_messages(path))
        assert {c.topic: c.msgtype for c in reader.connections} == TYPES


CHILD = """
import sys
from std_msgs.msg import Float64
from gear_rig.recording import McapRecorder
rec = McapRecorder(sys.argv[1], chunk_size_bytes=4096)
rec.add_rig_metadata(config_yaml="", parameters_json="{}", seed=0)
for k in range(2000):
    rec.write("/gear_rig/cmd/speed", Float64(data=float(k)), k)
print(2000, flush=True)
sys.stdin.read()
"""


@pytest.mark.slow
def test_sigkill_loses_at_most_the_open_chunk(tmp_path):
    path = tmp_path / "killed.mcap"
    repo = str(Path(__file__).resolve().parent.parent)
    child = subprocess.Popen([sys.executable, "-c", CHILD, str(path)], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, text=True, cwd=repo,
                             env={**os.environ, "PYTHONPATH": repo})
    written = int(child.stdout.readline())
    child.send_signal(signal.SIGKILL)
    child.wait(timeout=30)
    values = [m.data for _, _, _, m in read_messages(path)]
    per_chunk = 4096 // 40  # a Float64 message record is ~40 bytes inside a chunk
    assert values == [float(k) for k in range(len(values))]
    assert written - per_chunk <= len(values) <= written


def test_recording_path_names_a_file_by_date_in_a_directory(tmp_path):
    import datetime

    from gear_rig.recording.writer import recording_path

    when = datetime.datetime(2026, 12, 13, 7, 30, 5)
    assert recording_path(tmp_path, when) == tmp_path / "gear_rig_20261213_073005.mcap"
    assert recording_path(str(tmp_path / "new") + "/", when) == tmp_path / "new" / "gear_rig_20261213_073005.mcap"
    assert recording_path(tmp_path / "run.mcap", when) == tmp_path / "run.mcap"


class _FailingRecorder:
    """Stands in for McapRecorder: the third write fails like a full disk."""

    path = "/full/disk.mcap"

    def __init__(self):
        self.written, self.closed = [], False

    def write_cdr(self, topic, type_name, data, log_time_ns):
        if len(self.written) == 2:
            raise OSError(28, "No space left on device")
        self.written.append((topic, log_time_ns))

    def close(self):
        self.closed = True


def test_background_recorder_writes_in_order_and_survives_a_write_error():
    from std_msgs.msg import Float64

    from gear_rig.recording.background import BackgroundRecorder

    fake = _FailingRecorder()
    rec = BackgroundRecorder(fake)
    for k in range(5):
        rec.write("/x", Float64(data=float(k)), k)   # never raises into the caller
    rec.close()
    rec.close()
    assert fake.written == [("/x", 0), ("/x", 1)] and fake.closed
    assert "No space left on device" in str(rec.error) and not rec.recording


def test_background_recorder_round_trip(tmp_path):
    from std_msgs.msg import Float64

    from gear_rig.recording import McapRecorder, read_messages
    from gear_rig.recording.background import BackgroundRecorder

    rec = BackgroundRecorder(McapRecorder(tmp_path / "bg.mcap"))
    rec.recorder.add_rig_metadata(config_yaml="name: x", parameters_json="{}", seed=0)
    for k in range(500):
        rec.write("/gear_rig/cmd/speed", Float64(data=float(k)), 1000 * k)
    rec.close()
    values = [msg.data for _, _, _, msg in read_messages(tmp_path / "bg.mcap")]
    assert values == [float(k) for k in range(500)] and rec.error is None
