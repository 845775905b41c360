"""``ros2 run gear_rig multi_rig --rigs N``: N virtual rigs in one process, on one executor.

Each rig is a `SimNode` (gear_rig/ros/sim_node.py) under its own namespace, ``/rig0`` .. ``/rig<N-1>`` (``--prefix``),
with its own loop thread, engine, pacing and /diagnostics status; the ROS arguments after ``--ros-args`` (``-p
sample_rate_hz:=20000``, a ``--params-file``) apply to every rig, and rig i gets ``seed`` and ``instance_seed`` +i
(``--same-seeds``: all the given ones), so the fleet is N different gearboxes on N different days. The engines of
one rig file share their set-up (gear_rig/engine/core/shared.py: one reduction, one set of discrete systems, one
start state per operating point), and each rig's outputs run on its own loop thread instead of the process-wide
output worker, which N rigs would queue on. N nodes as N processes: launch/multi_rig.launch.py (``mode:=processes``);
which of the two holds more rigs in real time: docs/ros.md, "Many rigs" (scripts/bench_multi_rig.py).

  ros2 run gear_rig multi_rig --rigs 8 --ros-args -p sample_rate_hz:=20000.0 -p initial_speed_rad_s:=150.0
  python -m gear_rig.ros.multi_rig --rigs 8 --ros-args -p sample_rate_hz:=20000.0
"""

from __future__ import annotations

import argparse
import sys

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.parameter import Parameter

from gear_rig.errors import GearRigError
from gear_rig.model.assembly import assemble
from gear_rig.model.config_load import load_config
from gear_rig.model.schema import one_line
from gear_rig.ros import lifecycle, params

MAX_RIGS = 256


def parse_arguments(argv: list[str]) -> tuple[argparse.Namespace, list[str]]:
    """(this program's options, the ROS arguments) of a command line ``[options] [--ros-args ...]``."""
    own, ros = (argv[:argv.index("--ros-args")], argv[argv.index("--ros-args"):]) if "--ros-args" in argv \
        else (argv, [])
    ap = argparse.ArgumentParser(prog="multi_rig", description=__doc__.split("\n\n")[0])
    ap.add_argument("--rigs", type=int, default=2, help=f"number of rigs (1 .. {MAX_RIGS}, default 2)")
    ap.add_argument("--prefix", default="rig", help="namespace prefix: /<prefix>0 .. (default rig)")
    ap.add_argument("--same-seeds", action="store_true", help="every rig with the given seed and instance_seed")
    args = ap.parse_args(own)
    if not 1 <= args.rigs <= MAX_RIGS:
        ap.error(f"--rigs must be in 1 .. {MAX_RIGS}, got {args.rigs}")
    if not args.prefix.isidentifier():
        ap.error(f"--prefix must be a ROS name token (letters, digits, _), got {args.prefix!r}")
    return args, ros


def _given(ros_args: list[str], name: str, default: int) -> int:
    """The value of ``-p name:=int`` among the ROS arguments (the last one), else the default."""
    value = default
    for i, arg in enumerate(ros_args[:-1]):
        if arg in ("-p", "--param") and ros_args[i + 1].startswith(f"{name}:="):
            try:
                value = int(ros_args[i + 1].split(":=", 1)[1])
            except ValueError:
                pass            # the node refuses it with its own message
    return value


def make_rigs(n: int, prefix: str, ros_args: list[str], same_seeds: bool = False, **node_kwargs) -> list:
    """N SimNodes in the current ROS context, under /<prefix>i, with seeds spread unless same_seeds."""
    from gear_rig.engine.core import pipeline
    from gear_rig.ros.sim_node import SimNode

    pipeline.use_output_thread(False)     # each rig's outputs on its own loop thread
    seed, instance = _given(ros_args, "seed", 0), _given(ros_args, "instance_seed", 0)
    models: dict = {}

    def model_of(path):                 # one model per rig file: its engines share their set-up
        key = str(path)
        if key not in models:
            models[key] = assemble(load_config(path))
        return models[key]

    rigs = []
    try:
        for i in range(n):
            overrides = [] if same_seeds else [Parameter("seed", value=seed + i),
                                               Parameter("instance_seed", value=instance + i)]
            rigs.append(SimNode(namespace=f"/{prefix}{i}", parameter_overrides=overrides, model_loader=model_of,
                                **node_kwargs))
    except BaseException:
        for rig in rigs:
            rig.destroy_node()
        raise
    return rigs


def spin_rigs(rigs: list, stop: lifecycle.StopOnSignal) -> None:
    """Run every rig's callbacks on one executor until all have finished, a stop was requested or the context
    went (the wait returns at least every 0.1 s)."""
    executor = SingleThreadedExecutor()
    for rig in rigs:
        executor.add_node(rig)
    try:
        while rclpy.ok() and not stop.requested and not all(r.finished.done() for r in rigs):
            executor.spin_once(timeout_sec=0.1)
    finally:
        for rig in rigs:
            executor.remove_node(rig)
        executor.shutdown()


def main(args=None) -> int:
    """Entry point; exit status as the sim node's (0 stopped or ran for duration_s, 1 a rig failed, 2 bad input)."""
    log = rclpy.logging.get_logger("gear_rig.multi_rig")
    argv = list(sys.argv[1:] if args is None else args)
    opts, ros_args = parse_arguments(argv)
    stop = lifecycle.StopOnSignal()
    try:
        params.check_params_files(ros_args)
        problem = lifecycle.init(["multi_rig", *ros_args])
    except GearRigError as exc:
        problem = one_line(exc)
    if problem:
        log.error(problem)
        stop.restore()
        return 2
    rigs, status = [], 0
    try:
        rigs = make_rigs(opts.rigs, opts.prefix, ros_args, opts.same_seeds)
        log.info(f"{len(rigs)} rigs under /{opts.prefix}0 .. /{opts.prefix}{len(rigs) - 1}")
        spin_rigs(rigs, stop)
        if any(r.finished.done() and r.finished.exception() is not None for r in rigs):
            status = 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (GearRigError, FileNotFoundError) as exc:
        log.error(one_line(exc))
        status = 2
    finally:
        for rig in rigs:
            rig.destroy_node()      # stops and joins its loop thread, closes its recording
        rclpy.try_shutdown()
        stop.restore()
    return status


if __name__ == "__main__":
    raise SystemExit(main())
