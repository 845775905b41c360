"""The rosbag2 bag metadata (version 9) that rosbag2's MCAP plugin embeds in every file it writes.

``MCAPStorage::update_metadata`` (``rosbag2_storage_mcap/src/mcap_storage.cpp``, jazzy) writes a
metadata record named ``rosbag2`` with one key ``serialized_metadata`` holding the YAML of
``rosbag2_storage::BagMetadata`` (``rosbag2_storage/include/rosbag2_storage/yaml.hpp``);
``ros2 bag info``/``play`` read it back from a bare ``.mcap``. The same YAML is the
``metadata.yaml`` of a rosbag2 directory (top-level key ``rosbag2_bagfile_information``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import yaml

from gear_rig.recording.qos import OfferedQos

BAG_METADATA_VERSION = 9
ROSBAG2_RECORD_NAME = "rosbag2"
ROSBAG2_RECORD_KEY = "serialized_metadata"


@dataclass
class TopicStats:
    """What the bag metadata says about one topic; times are int nanoseconds."""

    name: str
    type_name: str
    offered_qos: list[OfferedQos]
    type_hash: str = ""
    serialization_format: str = "cdr"
    message_count: int = 0


@dataclass
class BagStats:
    """Running totals a writer keeps for the bag metadata; times are int nanoseconds."""

    topics: dict[str, TopicStats] = field(default_factory=dict)
    message_count: int = 0
    start_time_ns: int | None = None
    end_time_ns: int | None = None

    def count(self, topic: str, log_time_ns: int) -> None:
        """Account for one message on ``topic`` logged at ``log_time_ns``."""
        self.topics[topic].message_count += 1
        self.message_count += 1
        if self.start_time_ns is None or log_time_ns < self.start_time_ns:
            self.start_time_ns = log_time_ns
        if self.end_time_ns is None or log_time_ns > self.end_time_ns:
            self.end_time_ns = log_time_ns


def bag_metadata(stats: BagStats, file_name: str, *, ros_distro: str = "jazzy",
                 compression_format: str = "") -> dict:
    """``BagMetadata`` as the nested dict ``YAML::convert<BagMetadata>::encode`` builds."""
    start_ns = stats.start_time_ns or 0
    duration_ns = (stats.end_time_ns - start_ns) if stats.end_time_ns is not None else 0
    topics = [{
        "topic_metadata": {
            "name": t.name,
            "type": t.type_name,
            "serialization_format": t.serialization_format,
            "offered_qos_profiles": [q.as_dict() for q in t.offered_qos],
            "type_description_hash": t.type_hash,
        },
        "message_count": t.message_count,
    } for t in stats.topics.values()]
    return {
        "version": BAG_METADATA_VERSION,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration_ns},
        "starting_time": {"nanoseconds_since_epoch": start_ns},
        "message_count": stats.message_count,
        "topics_with_message_count": topics,
        # MCAP chunk compression is not rosbag2 "compression" (that would be file/message mode).
        "compression_format": compression_format,
        "compression_mode": "",
        "relative_file_paths": [file_name],
        "files": [{
            "path": file_name,
            "starting_time": {"nanoseconds_since_epoch": start_ns},
            "duration": {"nanoseconds": duration_ns},
            "message_count": stats.message_count,
        }],
        "custom_data": {},
        "ros_distro": ros_distro,
    }


def split_bag_metadata(parts: list[tuple[str, BagStats]], *, ros_distro: str = "jazzy") -> dict:
    """``BagMetadata`` of a split bag: one entry per file (in order) under ``files`` and ``relative_file_paths``,
    the topics' message counts and the time range summed over the files (rosbag2's ``metadata.yaml``)."""
    total = BagStats()
    for _name, stats in parts:
        for topic, t in stats.topics.items():
            if topic not in total.topics:
                total.topics[topic] = TopicStats(t.name, t.type_name, t.offered_qos, t.type_hash,
                                                 t.serialization_format)
            total.topics[topic].message_count += t.message_count
        total.message_count += stats.message_count
        for ns in (stats.start_time_ns, stats.end_time_ns):
            if ns is not None:
                total.start_time_ns = ns if total.start_time_ns is None else min(total.start_time_ns, ns)
                total.end_time_ns = ns if total.end_time_ns is None else max(total.end_time_ns, ns)
    info = bag_metadata(total, parts[0][0] if parts else "", ros_distro=ros_distro)
    info["relative_file_paths"] = [name for name, _ in parts]
    files = []
    for name, stats in parts:
        start = stats.start_time_ns or 0
        files.append({"path": name, "starting_time": {"nanoseconds_since_epoch": start},
                      "duration": {"nanoseconds": (stats.end_time_ns - start) if stats.end_time_ns is not None else 0},
                      "message_count": stats.message_count})
    info["files"] = files
    return info


# libyaml's emitter when PyYAML has it (the metadata of a short fleet run took 19 ms in the pure-Python one); the
# same document either way (test/test_recording.py)
_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


def serialized_metadata(stats: BagStats, file_name: str) -> str:
    """YAML text for the ``rosbag2`` MCAP metadata record's ``serialized_metadata`` key."""
    return yaml.dump(bag_metadata(stats, file_name), Dumper=_DUMPER, sort_keys=False, default_flow_style=False)

