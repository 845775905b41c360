"""gear_rig/ros/multi_rig.py: N rigs in one process under /rig0 .., each with its own seeds, ending together; bad
options are one line. ROS runs inside the loopback-only namespace of scripts/test.sh (private ROS_DOMAIN_ID)."""

from __future__ import annotations

import subprocess
import sys

import pytest

pytest.importorskip("rclpy")

from gear_rig.ros import multi_rig  # noqa: E402

from rigs import REPO_ROOT  # noqa: E402


def test_options_and_ros_arguments_are_split():
    opts, ros = multi_rig.parse_arguments(["--rigs", "3", "--ros-args", "-p", "seed:=7", "-p", "realtime:=false"])
    assert opts.rigs == 3 and opts.prefix == "rig" and ros[0] == "--ros-args"
    assert multi_rig._given(ros, "seed", 0) == 7 and multi_rig._given(ros, "instance_seed", 5) == 5


@pytest.mark.parametrize("argv", [["--rigs", "0"], ["--rigs", "x"], ["--prefix", "a/b"]])
def test_bad_options_are_refused(argv):
    with pytest.raises(SystemExit) as exc:
        multi_rig.parse_arguments(argv)
    assert exc.value.code == 2


def test_a_host_runs_its_rigs_under_their_namespaces_and_exits_when_they_are_done():
    proc = subprocess.run([sys.executable, "-m", "gear_rig.ros.multi_rig", "--rigs", "3", "--ros-args",
                           "-p", "realtime:=false", "-p", "duration_s:=0.02", "-p", "sample_rate_hz:=5000.0",
                           "-p", "initial_speed_rad_s:=100.0", "-p", "channels:=tacho,acc_b1a.x"],
                          capture_output=True, text=True, timeout=300, cwd=REPO_ROOT)
    assert proc.returncode == 0, proc.stderr
    for i in range(3):
        assert f"[rig{i}.sim]: cm_rig: 3 channels at 5000 Hz" in proc.stderr, proc.stderr
    assert "3 rigs under /rig0 .. /rig2" in proc.stderr


def test_a_bad_parameter_stops_the_host_with_one_line():
    proc = subprocess.run([sys.executable, "-m", "gear_rig.ros.multi_rig", "--rigs", "2", "--ros-args",
                           "-p", "realtime:=false", "-p", "channels:=acc_b1a.q"],
                          capture_output=True, text=True, timeout=300, cwd=REPO_ROOT)
    assert proc.returncode == 2
    assert "acc_b1a.q" in proc.stderr and "Traceback" not in proc.stderr
