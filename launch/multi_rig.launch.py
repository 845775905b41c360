"""Launch N gear_rig rigs under /rig0 .. /rig<N-1>: N sim node processes (mode:=processes, the default), or one
process hosting them all on one executor (mode:=host, gear_rig/ros/multi_rig.py). Rig i gets seed and instance_seed
+i; every other parameter comes from config/sim_params.yaml and the overrides.

  ros2 launch gear_rig multi_rig.launch.py rigs:=8 sample_rate_hz:=20000.0 initial_speed_rad_s:=150.0
  ros2 launch gear_rig multi_rig.launch.py rigs:=8 mode:=host sample_rate_hz:=20000.0
"""

from pathlib import Path  # noqa: I001 - `launch` is the ROS package, not this repo's launch/ folder

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

# Launch arguments that override the parameter file when given (non-empty), with their types.
OVERRIDES = {"config": str, "scenario": str, "duration_s": float, "realtime": bool, "sample_rate_hz": float,
             "block_duration_s": float, "typed_rate_hz": float, "initial_speed_rad_s": float,
             "initial_torque_n_m": float, "channels": str}


def _default_params_file() -> str:
    try:
        from ament_index_python.packages import get_package_share_directory
        return str(Path(get_package_share_directory("gear_rig")) / "config" / "sim_params.yaml")
    except Exception:  # noqa: BLE001 - package not installed: use the source tree
        return str(Path(__file__).resolve().parent.parent / "config" / "sim_params.yaml")


def _convert(text: str, kind: type):
    if kind is bool:
        if text.lower() not in ("true", "false"):
            raise ValueError(f"launch argument must be true or false, got {text!r}")
        return text.lower() == "true"
    return text if kind is str else kind(text)


def _rigs(context):
    n = int(LaunchConfiguration("rigs").perform(context))
    mode = LaunchConfiguration("mode").perform(context)
    if n < 1 or mode not in ("processes", "host"):
        raise ValueError(f"rigs must be >= 1 and mode processes or host, got rigs={n}, mode={mode!r}")
    params_file = LaunchConfiguration("params_file").perform(context)
    seed = int(LaunchConfiguration("seed").perform(context))
    overrides = {}
    for name, kind in OVERRIDES.items():
        text = LaunchConfiguration(name).perform(context)
        if text:
            overrides[name] = _convert(text, kind)
    if mode == "host":
        return [Node(package="gear_rig", executable="multi_rig", name="sim", output="screen", emulate_tty=True,
                     arguments=["--rigs", str(n)],
                     parameters=[params_file, {**overrides, "seed": seed, "instance_seed": seed}])]
    return [Node(package="gear_rig", executable="sim", name="sim", namespace=f"/rig{i}", output="screen",
                 emulate_tty=True, parameters=[params_file, {**overrides, "seed": seed + i, "instance_seed": seed + i}])
            for i in range(n)]


def generate_launch_description() -> LaunchDescription:
    args = [DeclareLaunchArgument("rigs", default_value="2", description="number of rigs"),
            DeclareLaunchArgument("mode", default_value="processes", description="processes or host"),
            DeclareLaunchArgument("seed", default_value="0", description="seed of rig 0 (rig i: seed + i)"),
            DeclareLaunchArgument("params_file", default_value=_default_params_file(),
                                  description="parameter YAML for every rig")]
    args += [DeclareLaunchArgument(name, default_value="", description=f"override parameter {name} (empty = file)")
             for name in OVERRIDES]
    return LaunchDescription([*args, OpaqueFunction(function=_rigs)])
