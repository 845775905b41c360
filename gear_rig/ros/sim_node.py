"""``ros2 run gear_rig sim``: the virtual rig, stepping the engine in blocks and publishing them.

One loop thread owns the engine: it applies the last valid commands and faults, steps one block,
waits for the block's deadline (real time) and publishes. Executor callbacks (commands, parameter
sets) only validate and hand values to the loop thread under a lock. Topics and parameters: docs/ros.md.
"""

from __future__ import annotations

import importlib
import itertools
import math
import sys
import threading
import time
from collections.abc import Callable

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.task import Future
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64, Float64MultiArray, String

from gear_rig.errors import ConfigError, GearRigError, RecordingError
from gear_rig.model.schema import one_line
from gear_rig.ros import conversions, lifecycle, params, sim_faults
from gear_rig.ros.pacing import LateBlockWarner, Pacer
from gear_rig.ros.qos import LATCHED_QOS, VIBRATION_QOS
from gear_rig.ros.sim_blocks import node_blocks
from gear_rig.ros.sim_diagnostics import DiagState, publish_diagnostics

Tap = Callable[[str, object, int], None]
"""A recorder hook: ``tap(topic, msg, stamp_ns)`` for every message published or command received.
Called on the loop thread (published) or an executor thread (commands); it must serialize at once."""

ACK_TIMEOUT = Duration(seconds=2.0)  # non-real-time flow control: longest wait for a stuck subscriber
LATE_WARNING_PERIOD_S = 5.0  # log "falling behind real time" at most this often
REFUSAL_LOG_PERIOD_S = 1.0   # log refused commands of one kind at most this often
WAIT_LOG_PERIOD_S = 5.0      # while waiting for subscribers, say so this often
MAX_ACTIONS = 1000           # applied actions kept in memory once the clock is anchored (each is also recorded)


class SimNode(Node):
    """The rig node. ``engine_api``: a module with the gear_rig.engine API (tests pass a fake)."""

    def __init__(self, *, engine_api=None, model_loader=None, **node_kwargs) -> None:
        node_kwargs.setdefault("namespace", "gear_rig")
        super().__init__("sim", **node_kwargs)
        self.params = p = params.declare(self)  # before the heavy imports: a bad parameter is refused at once
        # the engine, numba and scipy (seconds to import), the rig's model, and the action log that records
        from threadpoolctl import threadpool_limits

        from gear_rig.engine.scenario.actions import ActionLog
        from gear_rig.model.assembly import assemble
        from gear_rig.model.config_load import load_config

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
        self._action_log = ActionLog
        engine = self._new_engine(p.faults)
        self.live_faults = sim_faults.LiveFaults(engine, (self.model.config.source_yaml,
                                                                  str(p.config or "rig"), self.engine_settings),
                                                 self.get_logger())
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
        self._typed_args = (names, units, accelerometers, params.cm_bands(p))

        self.taps: list[Tap] = []
        self._lock = threading.Lock()
        self._pending_speed: float | None = None
        self._pending_torque: float | None = None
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
        from geometry_msgs.msg import Vector3Stamped
        self._pub_fault_summary = self.create_publisher(Vector3Stamped, "fault_summary", LATCHED_QOS)
        self._pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self._pub_clock = None if p.realtime else self.create_publisher(Clock, "/clock", 10)
        from gear_rig.ros.sim_typed import TypedTopics
        self.typed = TypedTopics(self, *self._typed_args)
        self._publish_frames(sensors)
        self._sub_speed = self.create_subscription(Float64, "cmd/speed", self._on_speed, 10)
        self._sub_torque = self.create_subscription(Float64, "cmd/torque", self._on_torque, 10)
        from gear_rig.ros.sim_parameters import ParameterCallbacks
        ParameterCallbacks(self).register()

        self.recording_problem = ""
        self.clock_anchored = False
        self.recorder = self.open_recorder(p.record) if p.record else None
        from gear_rig.ros.sim_recording import ExtraTopics
        self.extra_topics = ExtraTopics(self, params.record_topics(p))
        self.pacer: Pacer | None = None
        from gear_rig.ros.sim_services import Controls
        self.controls = Controls(self)
        self.blocks_published = 0
        self.finished = Future()
        self.stop_event = threading.Event()
        self._thread = threading.Thread(target=self._run, name="gear_rig_sim_loop", daemon=True)
        self._thread.start()
        self.get_logger().info(
            f"{self.model.config.name}: {len(names)} channels at {p.sample_rate_hz:g} Hz, blocks of "
            f"{self.block_samples} samples, {'real time' if p.realtime else 'as fast as possible (/clock)'}")

    # -- set-up ---------------------------------------------------------------------------------------------
    def _new_engine(self, faults_text: str):
        """A fresh engine at t = 0 with the node's seeds and the faults of ``faults_text``, as ``self.engine``. Every
        command and fault change is logged at the sample it is applied, for `gear-rig simulate --from`."""
        try:
            engine = self._api.Engine(self.model, self.engine_settings, seed=self.params.seed)
        except (TypeError, ValueError, KeyError, IndexError) as exc:  # ConfigError included: bad sensors, rates
            raise ConfigError(f"engine: {exc}") from None
        self.engine = self._action_log(engine, self._on_applied)
        self.engine.set_faults(sim_faults.validate(self._api, faults_text, self.model))
        return self.engine

    def rebuild_engine(self) -> None:
        """Loop thread (the reset service): the start state again, the same seeds, the faults parameter as it is."""
        with self._lock:
            self._pending_speed = self._pending_torque = None
            self.clock_anchored = False
        self.live_faults.poll()  # what was on its way is superseded by the parameter's value
        engine = self._new_engine(self.get_parameter("faults").value)
        self.live_faults.rebind(engine)
        self.fault_onset = None
        self.typed.reset()

    def _publish_frames(self, sensors) -> None:
        """The static TF tree on /tf_static (gear_rig/ros/frames.py), where tf2_msgs is installed."""
        from gear_rig.ros import frames
        from gear_rig.ros.qos import TF_STATIC_QOS

        self.frames = frames.frames(self.model, sensors)
        self._pub_tf = None
        if not frames.tf2_msgs_available():
            self.get_logger().info("tf2_msgs is not installed (the PyPI wheels lack it): no /tf_static; the frames "
                                   "are listed in docs/ros.md, 'Frames'")
            return
        from tf2_msgs.msg import TFMessage
        self._pub_tf = self.create_publisher(TFMessage, "/tf_static", TF_STATIC_QOS)
        self._pub_tf.publish(frames.tf_message(self.frames, self.get_clock().now().nanoseconds))

    def open_recorder(self, target: str):
        """A NodeRecorder on `target` (a file, or a directory: a file named by date in it). An unwritable target is
        logged and reported on /diagnostics (the rig runs on without recording); None then."""
        from gear_rig.ros.sim_recording import NodeRecorder

        try:
            recorder = NodeRecorder(self, target)
        except RecordingError as exc:
            self.recording_problem = str(exc)
            self.get_logger().error(f"not recording: {exc}")
            return None
        self.recording_problem = ""
        self.get_logger().info(f"recording to {recorder.path}")
        return recorder

    @property
    def applied_topic(self) -> str:
        return f"{self.get_namespace().rstrip('/')}/applied_commands"

    @staticmethod
    def applied_msg(sample_index: int, kind: str, value) -> String:
        from gear_rig.recording.reproduce import applied_action_json
        return String(data=applied_action_json(sample_index, kind, value))

    @property
    def stamp_offset_ns(self) -> int:
        return self._stamp_offset_ns

    @property
    def clock_kind(self) -> str:
        return "wall" if self.params.realtime else "simulation"

    def _on_applied(self, sample_index: int, kind: str, value) -> None:
        """Record (never publish) what the engine applied and when; taps see it like a message. Actions applied
        while the node is still being built are written when the recorder opens."""
        if getattr(self, "recorder", None) is None:
            return
        t = sample_index / self.params.sample_rate_hz
        self._tap(self.applied_topic, self.applied_msg(sample_index, kind, value), self.sim_stamp_ns(t))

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

    def refused_set(self, reason: str) -> None:
        """Count and log a refused parameter set."""
        with self._lock:
            self.refused_parameter_sets += 1
        self.get_logger().warning(f"refused parameter set: {reason}")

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
        if self.taps or self.recorder is not None:
            self._tap(f"{self.get_namespace().rstrip('/')}/cmd/{kind}", Float64(data=float(value)),
                      self.sim_stamp_ns())

    # -- the loop thread -------------------------------------------------------------------------------------
    def sim_stamp_ns(self, time_s: float | None = None) -> int:
        """ROS stamp (ns) of a simulated time (default: now in the simulation)."""
        t = self.engine.time_s if time_s is None else time_s
        return self._stamp_offset_ns + round(t * 1e9)

    def apply_pending(self) -> None:
        with self._lock:
            speed, torque = self._pending_speed, self._pending_torque
            self._pending_speed = self._pending_torque = None
        prepared = self.live_faults.poll()
        try:  # everything was validated already; an engine that still refuses must not stop the rig
            if speed is not None:
                self.engine.set_speed_command(speed)
            if torque is not None:
                self.engine.set_torque_command(torque)
            if prepared is not None:
                if prepared.mesh_tables is None:
                    self.engine.set_faults(prepared.faults)
                else:  # resolved in the callback by Faults.resolved: the engine's own checks, not run twice
                    self.engine.set_faults(prepared.faults, mesh_tables=prepared.mesh_tables, resolved=True)
                self.fault_onset = self.engine.sample_index
        except (ValueError, TypeError) as exc:
            self.get_logger().error(f"engine refused a validated input, keeping the previous one: {exc}")
        actions = self.engine.actions  # each is recorded; the log in memory stays bounded on a long run
        if self.clock_anchored and len(actions) > MAX_ACTIONS:
            del actions[:len(actions) - MAX_ACTIONS // 2]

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
        try:
            if not self._wait_for_subscribers():
                return
            diag = DiagState(time.monotonic(), 0.0)
            while True:
                diag, reset = self._simulate(diag)
                if reset is None:
                    break
                self.controls.do_reset(reset)  # a fresh engine at t = 0, the same seeds (gear_rig/ros/sim_services.py)
            self._publish_diagnostics(diag)
        except Exception as exc:  # noqa: BLE001 - report any engine failure, then stop publishing
            self.get_logger().error(f"simulation stopped: {type(exc).__name__}: {one_line(exc)}")
            if not self.finished.done():
                self.finished.set_exception(exc)
        finally:
            self.controls.fail_pending_reset()
            if not self.finished.done():
                self.finished.set_result(self.blocks_published)

    def _simulate(self, diag: DiagState):
        """One run from the engine's current state until its end, a stop or a reset request: (diagnostics state,
        the reset request or None)."""
        p = self.params
        self._published_faults = None
        # The first block costs more than the others (the engine computes its steady start state and its
        # discrete system), so it is made before the clock is anchored: otherwise every start is late.
        blocks = node_blocks(self)
        first = next(blocks, None)
        self._stamp_offset_ns = self.get_clock().now().nanoseconds if p.realtime else 0
        with self._lock:
            self.clock_anchored = True
            recorder = self.recorder
        if recorder is not None:
            recorder.anchor(self._stamp_offset_ns, self.clock_kind)
        if p.realtime:
            self.pacer = Pacer(p.block_duration_s, p.max_lag_s, self.stop_event)
            self.pacer.start()
            self._late_warner.start(self.engine.time_s - p.block_duration_s)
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
            reset = self.controls.take_reset()
            if reset is not None:
                return diag, reset
            if self._pub_clock is None or self.blocks_published % (VIBRATION_QOS.depth // 2):
                continue
            # As fast as possible, yet lossless for reliable subscribers: never more than half the
            # keep-last depth in flight (returns at once when nobody subscribes).
            self._pub_vibration.wait_for_all_acked(ACK_TIMEOUT)
        return diag, None

    def _tap(self, topic: str, msg: object, stamp_ns: int) -> None:
        recorder = self.recorder
        if recorder is not None:
            recorder.tap(topic, msg, stamp_ns)
        for tap in self.taps:
            tap(topic, msg, stamp_ns)

    def send(self, pub, msg, stamp_ns: int) -> None:
        """Publish ``msg`` and hand it to the recorder and taps at log time ``stamp_ns``."""
        pub.publish(msg)
        if self.taps or self.recorder is not None:
            self._tap(pub.topic_name, msg, stamp_ns)

    def _publish(self, block) -> None:
        n, fs = block.data.shape[0], self.params.sample_rate_hz
        start_ns = self.sim_stamp_ns(block.start_index / fs)
        if self.engine.faults is not self._published_faults:
            self._publish_fault_state(block.start_index)
        if self._pub_clock is not None:
            clock = Clock()
            conversions.stamp_of(self.sim_stamp_ns((block.start_index + n - 1) / fs), clock.clock)
            self.send(self._pub_clock, clock, self.sim_stamp_ns())
        self.send(self._pub_vibration, self._block_msg.fill(block.data, start_ns), start_ns)
        self.blocks_published += 1
        self.typed.block(block, lambda index: self.sim_stamp_ns(index / fs))

    def _publish_fault_state(self, block_start: int) -> None:
        faults = self.engine.faults
        sample_index = self.fault_onset if self.fault_onset is not None else block_start
        self.fault_onset = None
        t = sample_index / self.params.sample_rate_hz
        d = faults.to_dict()
        self.send(self._pub_fault, conversions.fault_state_msg(d, t, sample_index), self.sim_stamp_ns(t))
        self.send(self._pub_fault_summary, conversions.fault_summary_msg(d, self.sim_stamp_ns(t)),
                  self.sim_stamp_ns(t))
        self._published_faults = faults

    def _publish_diagnostics(self, last: DiagState) -> DiagState:
        return publish_diagnostics(self, last)

    def destroy_node(self) -> None:
        """Stop the loop thread, close the recording, then destroy the node."""
        self.stop_event.set()
        self.controls.resume()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=10.0)
        self.live_faults.close()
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
