"""``ros2 run gear_rig sim``: the virtual rig, stepping the engine in blocks and publishing them.

One loop thread owns the engine: it applies the last valid commands and faults, steps one block,
waits for the block's deadline (real time) and publishes. Executor callbacks (commands, parameter
sets) only validate and hand values to the loop thread under a lock. Topics and parameters: docs/ros.md.
"""

from __future__ import annotations

import importlib
import itertools
import json
import math
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import asdict

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import SetParametersResult
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rclpy.task import Future
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64, Float64MultiArray, String
from threadpoolctl import threadpool_limits

from gear_rig.engine.scenario.actions import ActionLog, settings_to_dict
from gear_rig.errors import ConfigError, GearRigError, RecordingError
from gear_rig.model.assembly import assemble
from gear_rig.model.config_load import load_config
from gear_rig.model.schema import one_line
from gear_rig.recording.qos import BLOCK_STREAM_QOS
from gear_rig.recording.reproduce import applied_action_json
from gear_rig.ros import conversions, lifecycle, params
from gear_rig.ros.pacing import LateBlockWarner, Pacer
from gear_rig.ros.qos import from_rclpy_qos
from gear_rig.ros.sim_blocks import node_blocks
from gear_rig.ros.sim_diagnostics import DiagState, publish_diagnostics

Tap = Callable[[str, object, int], None]
"""A recorder hook: ``tap(topic, msg, stamp_ns)`` for every message published or command received.
Called on the loop thread (published) or an executor thread (commands); it must serialize at once."""

VIBRATION_QOS = QoSProfile(depth=BLOCK_STREAM_QOS.depth, reliability=ReliabilityPolicy.RELIABLE)
LATCHED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
ACK_TIMEOUT = Duration(seconds=2.0)  # non-real-time flow control: longest wait for a stuck subscriber
LATE_WARNING_PERIOD_S = 5.0  # log "falling behind real time" at most this often
REFUSAL_LOG_PERIOD_S = 1.0   # log refused commands of one kind at most this often
WAIT_LOG_PERIOD_S = 5.0      # while waiting for subscribers, say so this often


class SimNode(Node):
    """The rig node. ``engine_api``: a module with the gear_rig.engine API (tests pass a fake)."""

    def __init__(self, *, engine_api=None, model_loader=None, **node_kwargs) -> None:
        node_kwargs.setdefault("namespace", "gear_rig")
        super().__init__("sim", **node_kwargs)
        self.params = p = params.declare(self)
        if p.blas_threads:
            threadpool_limits(p.blas_threads)  # the package default is 1 (gear_rig/__init__.py)
        self._api = engine_api if engine_api is not None else importlib.import_module("gear_rig.engine")
        path = p.config or params.default_config_path()
        # model_loader(path): gear_rig/ros/multi_rig.py shares one model (and so the engines' set-up) among its rigs
        self.model = model_loader(path) if model_loader is not None else assemble(load_config(path))
        self.scenario = self._api.load_scenario(p.scenario) if p.scenario else None
        if self.scenario is not None:
            params.check_scenario(self.scenario, self.model, p)
        self.engine_settings = params.engine_settings(self._api, p, self.scenario)
        # Every command and fault change is logged at the sample it is applied, for `gear-rig simulate --from`.
        try:
            engine = self._api.Engine(self.model, self.engine_settings, seed=p.seed)
        except (TypeError, ValueError, KeyError, IndexError) as exc:  # ConfigError included: bad sensors, rates
            raise ConfigError(f"engine: {exc}") from None
        self.engine = ActionLog(engine, self._on_applied)
        self.engine.set_faults(params.parse_faults(self._api, p.faults, self.model))
        names = [c.name for c in self.engine.channels]
        units = [c.unit for c in self.engine.channels]
        self.block_samples = p.block_samples
        try:
            self._block_msg = conversions.BlockMessage(names, units, self.block_samples)
        except ValueError as exc:  # too big for one message (names block_duration_s), or bad channel names
            raise ConfigError(f"vibration message ({self.block_samples} samples of {len(names)} channels): "
                              f"{one_line(exc)}") from None
        sensors = self.engine_settings.sensors or self._api.default_sensors(self.model)
        accelerometers = {s.name for s in sensors if s.kind == "accelerometer"}
        self._typed = conversions.TypedMessages(conversions.typed_layout(names, units, self.model, accelerometers))
        self._typed_every = max(1, round(p.sample_rate_hz / p.typed_rate_hz))
        self._torque_per_load = conversions.shaft_torques_n_m(self.model, 1.0)

        self.taps: list[Tap] = []
        self._lock = threading.Lock()
        self._pending_speed: float | None = None
        self._pending_torque: float | None = None
        self._pending_faults = None
        self._parsed_faults: dict[str, object] = {}
        self._limits = {"max_speed_rad_s": p.max_speed_rad_s, "max_torque_n_m": p.max_torque_n_m}
        self.refused = {"speed": 0, "torque": 0}
        self.accepted = {"speed": 0, "torque": 0}
        self.refused_parameter_sets = 0
        self._refusal_log = {kind: [-math.inf, 0] for kind in self.refused}  # last log (monotonic s), suppressed
        # Stamp = this offset + simulation time. Real time: anchored to the wall clock when the first block is
        # ready (_run); until then the start-up time, so commands received meanwhile get wall-aligned stamps too.
        self._stamp_offset_ns = self.get_clock().now().nanoseconds if p.realtime else 0
        self.fault_onset: int | None = None  # first sample of the latest fault change, when known
        self._late_warner = LateBlockWarner(LATE_WARNING_PERIOD_S)
        self._period_max_lateness_s = 0.0

        self._pub_vibration = self.create_publisher(Float64MultiArray, "vibration", VIBRATION_QOS)
        self._pub_fault = self.create_publisher(String, "fault_state", LATCHED_QOS)
        self._pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self._pub_clock = None if p.realtime else self.create_publisher(Clock, "/clock", 10)
        self._make_typed_publishers()
        self._sub_speed = self.create_subscription(Float64, "cmd/speed", self._on_speed, 10)
        self._sub_torque = self.create_subscription(Float64, "cmd/torque", self._on_torque, 10)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._after_set_parameters)

        self.recording_problem = ""
        self.recorder = self._open_recorder(p.record) if p.record else None
        self.pacer: Pacer | None = None
        self.blocks_published = 0
        self.finished = Future()
        self.stop_event = threading.Event()
        self._thread = threading.Thread(target=self._run, name="gear_rig_sim_loop", daemon=True)
        self._thread.start()
        self.get_logger().info(
            f"{self.model.config.name}: {len(names)} channels at {p.sample_rate_hz:g} Hz, blocks of "
            f"{self.block_samples} samples, {'real time' if p.realtime else 'as fast as possible (/clock)'}")

    # -- set-up ---------------------------------------------------------------------------------------------
    def _make_typed_publishers(self) -> None:
        from geometry_msgs.msg import Vector3Stamped, WrenchStamped
        from sensor_msgs.msg import Imu, JointState

        lay, qos = self._typed.layout, qos_profile_sensor_data
        tok = conversions.topic_token
        self._pub_imu = [self.create_publisher(Imu, f"imu/{tok(t)}", qos) for t, _ in lay.accelerometers]
        self._pub_disp = [self.create_publisher(Vector3Stamped, f"displacement/{tok(t)}", qos)
                          for t, _ in lay.displacements]
        self._pub_wrench = [self.create_publisher(WrenchStamped, f"mesh_force/{tok(t)}", qos)
                            for t, _, _ in lay.mesh_forces]
        self._pub_joints = self.create_publisher(JointState, "joint_states", qos)

    def _open_recorder(self, target: str):
        """A BackgroundRecorder on `target` (a file, or a directory: a file named by date in it), tapping every
        published message and received command. An unwritable target is logged and reported on /diagnostics;
        the rig runs on without recording."""
        from gear_rig.recording.background import BackgroundRecorder
        from gear_rig.recording.writer import McapRecorder, recording_path

        offered = {pub.topic_name: from_rclpy_qos(pub.qos_profile) for pub in self.publishers}
        try:
            rec = McapRecorder(recording_path(target), qos_by_topic=offered,
                               compression=self.params.record_compression)
            settings = settings_to_dict(self.engine_settings, tuple(getattr(self.engine, "sensors", ()) or ()))
            rec.add_rig_metadata(config_yaml=self.model.config.source_yaml, seed=self.params.seed,
                                 parameters_json=json.dumps(asdict(self.params), sort_keys=True),
                                 engine_settings_json=json.dumps(settings, sort_keys=True))
        except RecordingError as exc:
            self.recording_problem = str(exc)
            self.get_logger().error(f"not recording: {exc}")
            return None
        background = BackgroundRecorder(rec)
        self.get_logger().info(f"recording to {rec.path}")
        for action in self.engine.actions:  # applied before the recorder existed (start-up faults)
            background.write(self._applied_topic, self._applied_msg(*action),
                             self.sim_stamp_ns(action[0] / self.params.sample_rate_hz))

        def tap(topic: str, msg: object, stamp_ns: int) -> None:
            # Log time = the message's stamp, as rosbag2 records: wall-aligned in real time, simulation time with
            # realtime:=false. The gear_rig_clock record (written when the clock is anchored) holds the offset,
            # so readers map log times back to simulation time and sample indices.
            background.write(topic, msg, stamp_ns)

        self.taps.append(tap)
        return background

    @property
    def _applied_topic(self) -> str:
        return f"{self.get_namespace().rstrip('/')}/applied_commands"

    @staticmethod
    def _applied_msg(sample_index: int, kind: str, value) -> String:
        return String(data=applied_action_json(sample_index, kind, value))

    def _on_applied(self, sample_index: int, kind: str, value) -> None:
        """Record (never publish) what the engine applied and when; taps see it like a message. Actions applied
        while the node is still being built are written when the recorder opens."""
        if getattr(self, "recorder", None) is None:
            return
        t = sample_index / self.params.sample_rate_hz
        self._tap(self._applied_topic, self._applied_msg(sample_index, kind, value), self.sim_stamp_ns(t))

    # -- executor callbacks: validate, then hand over to the loop thread -----------------------------------
    def _log_refusal(self, kind: str, text: str) -> None:
        """Log a refused command at most once per REFUSAL_LOG_PERIOD_S per kind, saying how many were refused
        since the last message (every one is also counted on /diagnostics)."""
        now = time.monotonic()
        with self._lock:
            state = self._refusal_log[kind]
            if now - state[0] < REFUSAL_LOG_PERIOD_S:
                state[1] += 1
                return
            suppressed, state[0], state[1] = state[1], now, 0
        more = f" ({suppressed} more refused since the last message)" if suppressed else ""
        self.get_logger().warning(text + more)

    def flush_refusals(self) -> None:
        """Log the refusals held back by the once-a-second limit when no new one came to carry them (called with
        each diagnostics message), so that every refused command is mentioned on the log."""
        now = time.monotonic()
        for kind, state in self._refusal_log.items():
            with self._lock:
                if not state[1] or now - state[0] < REFUSAL_LOG_PERIOD_S:
                    continue
                suppressed, state[0], state[1] = state[1], now, 0
            self.get_logger().warning(f"{suppressed} more {kind} command(s) refused since the last message "
                                      f"(limit {params.LIMIT_OF[kind]} = {self._limits[params.LIMIT_OF[kind]]:g})")

    def _command(self, kind: str, msg: Float64) -> None:
        self._tap(f"{self.get_namespace().rstrip('/')}/cmd/{kind}", msg, self.sim_stamp_ns())
        limit_name = params.LIMIT_OF[kind]
        value, limit = msg.data, self._limits[limit_name]
        if not math.isfinite(value) or abs(value) > limit:
            with self._lock:
                self.refused[kind] += 1
            self._log_refusal(kind, f"refused {kind} command {value!r}: must be finite with |value| <= {limit:g} "
                                    f"({limit_name}); keeping the last valid one")
            return
        with self._lock:
            self.accepted[kind] += 1
            if kind == "speed":
                self._pending_speed = value
            else:
                self._pending_torque = value

    def _on_speed(self, msg: Float64) -> None:
        self._command("speed", msg)

    def _on_torque(self, msg: Float64) -> None:
        self._command("torque", msg)

    def _on_set_parameters(self, changes) -> SetParametersResult:
        """Validate a parameter set on the executor thread (faults are parsed and checked here, never on the loop
        thread). Never raises: whatever goes wrong is a refusal with a reason, and the rig runs on."""
        try:
            reason = self._check_parameters(changes)
        except Exception as exc:  # noqa: BLE001 - an exception here would end the node
            reason = f"refused: {type(exc).__name__}: {exc}"
        if not reason:
            return SetParametersResult(successful=True)
        reason = one_line(reason)
        with self._lock:
            self.refused_parameter_sets += 1
        self.get_logger().warning(f"refused parameter set: {reason}")
        return SetParametersResult(successful=False, reason=reason)

    def _check_parameters(self, changes) -> str:
        for change in changes:
            if change.name not in params.LIVE:
                continue  # rclpy itself refuses read-only and undeclared parameters
            reason = params.check_live_parameter(change.name, change.value)
            if not reason and change.name == "faults":
                try:
                    self._parsed_faults[change.value] = params.parse_faults(self._api, change.value, self.model)
                except ConfigError as exc:
                    reason = str(exc)
            if reason:
                return reason
        return ""

    def _after_set_parameters(self, changes) -> None:
        try:
            for change in changes:
                if change.name == "faults":
                    faults = self._parsed_faults.pop(change.value, None)
                    self._parsed_faults.clear()
                    with self._lock:
                        self._pending_faults = faults or params.parse_faults(self._api, change.value, self.model)
                elif change.name in self._limits:
                    self._limits[change.name] = float(change.value)
        except Exception as exc:  # noqa: BLE001 - validated already; never let a callback end the node
            self.get_logger().error(f"could not apply a validated parameter set: {one_line(exc)}")

    def scenario_command(self, kind: str, value: float, ramp_s: float = 0.0) -> None:
        """A command from the scenario (a step, or a ramp over ramp_s): within the node's live limits it is applied
        and recorded on cmd/<kind> (as `gear-rig simulate` writes scenario commands: a ramp as its target at its
        start), else refused like a topic command."""
        limit_name = params.LIMIT_OF[kind]
        limit = self._limits[limit_name]
        if not abs(value) <= limit:  # possible only when the limit was lowered while running
            with self._lock:
                self.refused[kind] += 1
            self._log_refusal(kind, f"refused scenario {kind} command {value:g} at t = {self.engine.time_s:.3f} s: "
                                    f"|value| > {limit:g} ({limit_name}); keeping the last valid one")
            return
        if kind == "speed":
            self.engine.set_speed_command(value, ramp_s)
        else:
            self.engine.set_torque_command(value, ramp_s)
        if self.taps:
            self._tap(f"{self.get_namespace().rstrip('/')}/cmd/{kind}", Float64(data=float(value)),
                      self.sim_stamp_ns())

    # -- the loop thread -------------------------------------------------------------------------------------
    def sim_stamp_ns(self, time_s: float | None = None) -> int:
        """ROS stamp (ns) of a simulated time (default: now in the simulation)."""
        t = self.engine.time_s if time_s is None else time_s
        return self._stamp_offset_ns + round(t * 1e9)

    def apply_pending(self) -> None:
        with self._lock:
            speed, torque, faults = self._pending_speed, self._pending_torque, self._pending_faults
            self._pending_speed = self._pending_torque = self._pending_faults = None
        try:  # everything was validated already; an engine that still refuses must not stop the rig
            if speed is not None:
                self.engine.set_speed_command(speed)
            if torque is not None:
                self.engine.set_torque_command(torque)
            if faults is not None:
                self.engine.set_faults(faults)
                self.fault_onset = self.engine.sample_index
        except (ValueError, TypeError) as exc:
            self.get_logger().error(f"engine refused a validated input, keeping the previous one: {exc}")

    def _wait_for_subscribers(self) -> bool:
        """Wait until wait_for_subscribers subscribers match on vibration, saying so every WAIT_LOG_PERIOD_S;
        False if the node was stopped meanwhile."""
        wanted, next_log = self.params.wait_for_subscribers, time.monotonic()
        while (matched := self._pub_vibration.get_subscription_count()) < wanted:
            if time.monotonic() >= next_log:
                self.get_logger().info(f"waiting for {wanted} subscriber(s) on {self._pub_vibration.topic_name} "
                                       f"before simulating ({matched} matched)")
                next_log += WAIT_LOG_PERIOD_S
            if self.stop_event.wait(0.01):
                return False
        return True

    def _run(self) -> None:
        p = self.params
        try:
            if not self._wait_for_subscribers():
                return
            self._published_faults = None
            # The first block costs more than the others (the engine computes its steady start state and its
            # discrete system), so it is made before the clock is anchored: otherwise every start is late.
            blocks = node_blocks(self)
            first = next(blocks, None)
            self._stamp_offset_ns = self.get_clock().now().nanoseconds if p.realtime else 0
            if self.recorder is not None:
                self.recorder.add_clock_metadata(self._stamp_offset_ns, "wall" if p.realtime else "simulation")
            if p.realtime:
                self.pacer = Pacer(p.block_duration_s, p.max_lag_s, self.stop_event)
                self.pacer.start()
                self._late_warner.start(self.engine.time_s - p.block_duration_s)
            diag = DiagState(time.monotonic(), 0.0)
            for block in itertools.chain([first] if first is not None else [], blocks):
                if self.pacer is not None:
                    lateness_s = self.pacer.block_ready()
                    self._period_max_lateness_s = max(self._period_max_lateness_s, lateness_s)
                    warning = self._late_warner.block(lateness_s, self.engine.time_s)
                    if warning:
                        self.get_logger().warning(f"{warning} (the blocks are published late, none is dropped)")
                    if not self.pacer.wait_due():
                        break
                self._publish(block)
                if time.monotonic() - diag.wall_s >= p.diagnostics_period_s:
                    diag = self._publish_diagnostics(diag)
                if self._pub_clock is None or self.blocks_published % (VIBRATION_QOS.depth // 2):
                    continue
                # As fast as possible, yet lossless for reliable subscribers: never more than half the
                # keep-last depth in flight (returns at once when nobody subscribes).
                self._pub_vibration.wait_for_all_acked(ACK_TIMEOUT)
            self._publish_diagnostics(diag)
        except Exception as exc:  # noqa: BLE001 - report any engine failure, then stop publishing
            self.get_logger().error(f"simulation stopped: {type(exc).__name__}: {one_line(exc)}")
            if not self.finished.done():
                self.finished.set_exception(exc)
        finally:
            if not self.finished.done():
                self.finished.set_result(self.blocks_published)

    def _tap(self, topic: str, msg: object, stamp_ns: int) -> None:
        for tap in self.taps:
            tap(topic, msg, stamp_ns)

    def _send(self, pub, msg, stamp_ns: int) -> None:
        pub.publish(msg)
        if self.taps:
            self._tap(pub.topic_name, msg, stamp_ns)

    def _publish(self, block) -> None:
        n, fs = block.data.shape[0], self.params.sample_rate_hz
        start_ns = self.sim_stamp_ns(block.start_index / fs)
        if self.engine.faults is not self._published_faults:
            self._publish_fault_state(block.start_index)
        if self._pub_clock is not None:
            clock = Clock()
            conversions.stamp_of(self.sim_stamp_ns((block.start_index + n - 1) / fs), clock.clock)
            self._send(self._pub_clock, clock, self.sim_stamp_ns())
        self._send(self._pub_vibration, self._block_msg.fill(block.data), start_ns)
        self.blocks_published += 1
        first = -block.start_index % self._typed_every
        for row_index in range(first, n, self._typed_every):
            self._publish_typed(block.data[row_index], self.sim_stamp_ns((block.start_index + row_index) / fs))

    def _publish_typed(self, row: np.ndarray, stamp_ns: int) -> None:
        torques = {name: t * self.engine.torque_n_m for name, t in self._torque_per_load.items()}
        self._typed.fill(row, stamp_ns, self.engine.shaft_angles_rad(), self.engine.shaft_speeds_rad_s(), torques)
        for pub, msg in zip(self._pub_imu, self._typed.imu, strict=True):
            self._send(pub, msg, stamp_ns)
        for pub, msg in zip(self._pub_disp, self._typed.disp, strict=True):
            self._send(pub, msg, stamp_ns)
        for pub, msg in zip(self._pub_wrench, self._typed.wrench, strict=True):
            self._send(pub, msg, stamp_ns)
        self._send(self._pub_joints, self._typed.joints, stamp_ns)

    def _publish_fault_state(self, block_start: int) -> None:
        faults = self.engine.faults
        sample_index = self.fault_onset if self.fault_onset is not None else block_start
        self.fault_onset = None
        t = sample_index / self.params.sample_rate_hz
        self._send(self._pub_fault, conversions.fault_state_msg(faults.to_dict(), t, sample_index),
                   self.sim_stamp_ns(t))
        self._published_faults = faults

    def _publish_diagnostics(self, last: DiagState) -> DiagState:
        return publish_diagnostics(self, last)

    def destroy_node(self) -> None:
        """Stop the loop thread, close the recording, then destroy the node."""
        self.stop_event.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=10.0)
        if self.recorder is not None:
            try:
                self.recorder.close()
            except RecordingError as exc:
                self.get_logger().error(f"closing the recording failed: {exc}")
        super().destroy_node()


def main(args=None) -> int:
    """Entry point of ``ros2 run gear_rig sim`` and ``gear-rig sim``; returns the exit status (0: stopped or ran for
    duration_s; 1: the simulation failed; 2: bad start-up input, one line on the log).

    Shutdown order: a signal only sets a flag; the executor loop ends, ``destroy_node`` stops and joins the loop
    thread and closes the recording, and only then does the ROS context go."""
    log = rclpy.logging.get_logger("gear_rig.sim")
    argv = list(sys.argv if args is None else args)
    stop = lifecycle.StopOnSignal()
    try:
        params.check_params_files(argv)
        problem = lifecycle.init(argv)
    except GearRigError as exc:
        problem = one_line(exc)
    if problem:
        log.error(problem)
        stop.restore()
        return 2
    node = None
    status = 0
    try:
        node = SimNode()
        lifecycle.spin_until_finished(node, stop)
        if node.finished.done() and node.finished.exception() is not None:
            status = 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (GearRigError, FileNotFoundError) as exc:
        log.error(one_line(exc))
        status = 2
    finally:
        if node is not None:
            node.destroy_node()  # stops the loop thread first, then closes the recording
        rclpy.try_shutdown()
        stop.restore()
    return status


if __name__ == "__main__":
    raise SystemExit(main())
