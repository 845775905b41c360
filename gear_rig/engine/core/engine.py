"""The real-time time-domain engine: drive kinematics -> inputs -> reduced discrete dynamics (per-sample kernel with
the mesh-contact feedback) -> outputs (one BLAS product) -> sensors -> blocks.

Linear structural model about the rigid-body rotation (the torsional rigid mode is not an elastic state): prescribed
by the command for `drive.kind: ideal` (gear_rig/engine/drive/ideal.py), integrated under the speed loop for
`kind: motor` (gear_rig/engine/drive/controlled.py); the gear meshes' tooth contact is solved per sample where a
mesh has a contact model (gear_rig/engine/mesh/contact.py).
Gyroscopics are rescheduled on a speed grid (gear_rig/engine/core/schedule.py) at fixed sample indices, so results do
not depend on how a run is cut into `step` calls (bit for bit with the same cut, to rounding otherwise).
"""

from __future__ import annotations

import concurrent.futures
import math

import numpy as np

from gear_rig.engine.base import jit
from gear_rig.engine.base.types import Block, EngineSettings, default_sensors
from gear_rig.engine.bearings.loads import BearingLoads
from gear_rig.engine.bearings.wear import with_bearing_loss
from gear_rig.engine.core import kernels
from gear_rig.engine.core.inputs import InputBuilder
from gear_rig.engine.core.outputs import build_outputs
from gear_rig.engine.core.pipeline import output_pool
from gear_rig.engine.core.reduction import ReducedModel, relayout_inputs, rigid_inertia_kg_m2, split
from gear_rig.engine.core.scan import Scanner
from gear_rig.engine.core.schedule import SystemCache, auto_spacing_rad_s
from gear_rig.engine.core.start_state import steady_start
from gear_rig.engine.drive.ideal import Drive
from gear_rig.engine.faults import Faults
from gear_rig.engine.faults.bearing import defect_bearing_names
from gear_rig.engine.mesh.contact import MeshContact
from gear_rig.engine.sensors.chain import SensorChain
from gear_rig.engine.sensors.encoders import CHANNELS as ENCODER_CHANNELS
from gear_rig.errors import ConfigError

CHUNK_SAMPLES = 512     # samples per kernel call and output product (keeps the work arrays in cache)
LOAD_ZONE_SAMPLES = 512     # the bearing defects' load zone follows the commanded load at these sample indices


class Engine:
    """See docs/engine.md ("Engine API"). Speeds in rad/s (input shaft, signed), torque in N m, time in s."""

    def __init__(self, model, settings: EngineSettings | None = None, seed: int = 0):
        jit.warn_if_slow()
        self.base_model, self.settings = model, settings or EngineSettings()
        st = self.settings
        self.dt = 1.0 / st.sample_rate_hz
        self.sensors = st.sensors if st.sensors is not None else default_sensors(model, st.sample_rate_hz)
        cfg = model.config
        self.shaft_names = [s.name for s in cfg.shafts]
        self.tacho_shaft = self.shaft_names.index(st.tacho_shaft or cfg.drive.shaft)
        self.direction0 = float(cfg.drive.direction)
        self._seed = seed
        self.output_thread = True       # a chunk's outputs on the second core (gear_rig/engine/core/pipeline.py)
        self.contact = MeshContact(model, st, self.shaft_names)
        ratios = [model.train.speed_ratio[s] for s in self.shaft_names]
        self.controlled = cfg.drive.kind == "motor"
        if self.controlled:
            from gear_rig.engine.drive.controlled import ControlledDrive
            from gear_rig.model.excitation import load_shaft
            s_load = (cfg.drive.load.shaft if cfg.drive.load is not None and cfg.drive.load.shaft
                      else load_shaft(model))
            self.drive = ControlledDrive(cfg.drive, ratios, st.sample_rate_hz, rigid_inertia_kg_m2(model),
                                         model.train.speed_ratio[s_load], self.shaft_names.index(s_load),
                                         st.initial_speed_rad_s, st.initial_torque_n_m, self.direction0,
                                         np.random.SeedSequence(seed, spawn_key=(12, 0)),
                                         phase_rates=self.contact.phase_rates,
                                         phase_periods=self.contact.phase_periods,
                                         phase_offsets=self.contact.phase_offsets,
                                         input_shaft=self.shaft_names.index(cfg.drive.shaft))
        else:
            self.drive = Drive(ratios, st.sample_rate_hz, st.motor_time_constant_s, st.max_accel_rad_s2,
                               st.initial_speed_rad_s, phase_rates=self.contact.phase_rates,
                               phase_periods=self.contact.phase_periods, phase_offsets=self.contact.phase_offsets)
            self.drive.command = st.initial_speed_rad_s
        self._torque = (0, float(st.initial_torque_n_m), float(st.initial_torque_n_m), 0)  # (k0, from, to, samples)
        layout = build_outputs(model, st, self.sensors, self.shaft_names, self.contact.meshes, self.controlled, seed)
        self.output_rows, self.channels = layout.rows, layout.channels
        self.n_ideal, self.n_sensor_rows, self.n_encoder_rows = layout.n_ideal, layout.n_sensor_rows, \
            layout.n_encoder_rows
        self.n_published, self.first_dynamic = layout.n_published, layout.first_dynamic
        self.sensor_channel_specs, self.encoders = layout.sensor_channel_specs, layout.encoders
        self.extra_first, self._mesh_force_rows = layout.extra_first, layout.mesh_force_rows
        self.chain = SensorChain(self.sensor_channel_specs, st.sample_rate_hz, seed)
        self._faults = Faults()
        self.inputs = InputBuilder(model, self._faults, self.contact.meshes)
        self.seed = seed
        self._defect_bearings: tuple[str, ...] = ()
        self.bearing_defects = None          # BearingDefectSet of the faults' localized bearing defects
        self._load_key = None
        self._load_interval = -1
        self.sample_index = 0
        self._origin = 0
        self._set_reduced(model)
        self._sys = self._system(st.initial_speed_rad_s)
        self._z = np.zeros(2 * self._sys.n_states)
        nmc = self.contact.n_meshes
        self._dF = np.zeros(nmc)
        self._active = np.zeros(nmc, dtype=np.int64)
        self.contact_stats = np.zeros(3, dtype=np.int64)
        self._last_u = None
        self._checked = -1
        self._pending = None
        self._started = False
        self._buf = np.empty((0, len(self.channels)))
        self._bufs: dict = {}
        self._products: dict = {}

    # -- set-up -------------------------------------------------------------------------------------------------
    def _set_reduced(self, model) -> None:
        st = self.settings
        self.model = model
        self.reduced = ReducedModel(model, st.cutoff_hz, self.output_rows, st.motor_node, st.load_node,
                                    self._defect_bearings)
        lay = self.reduced.layout
        self.bearing_loads = (BearingLoads(model, self.reduced.B[:, lay.slices["torque"].start], self._defect_bearings)
                              if self._defect_bearings else None)
        self._load_key = None
        self._load_interval = -1
        spacing = st.speed_tolerance_rad_s
        if spacing is None:
            spacing = auto_spacing_rad_s(self.reduced, st.schedule_probe_speed_rad_s)
        self.speed_spacing_rad_s = spacing
        # a fixed tolerance keeps the grid at multiples of it (the engine before the error-controlled grid did so)
        origin = 0.0 if st.speed_tolerance_rad_s is not None else st.initial_speed_rad_s
        if getattr(self, "_cache", None) is not None:
            self._cache.close()
        self._cache = SystemCache(self.reduced, self.dt, spacing, st.max_cached_systems, origin)
        self._products = {}
        self._fb_cols = self.contact.feedback_columns(lay)
        self._bearing_cols = lay.columns(["bearing"])
        obs0 = self.n_published
        self._obs_rows = np.arange(obs0, obs0 + 2 * self.contact.n_meshes)
        self.transfer = self._transfer_path(model)

    def _transfer_path(self, model):
        """The ring sensors' rotating transfer path (gear_rig/engine/sensors/transfer_path.py), None without one."""
        if not any(stage.config.ring_sensors for stage in model.planetary):
            return None
        from gear_rig.engine.sensors.transfer_path import RingTransferPath
        from gear_rig.model.planetary.loads import elastic_static, stage_mesh_forces
        q = elastic_static(model, self.reduced.B[:, self.reduced.layout.slices["torque"].start])
        n_par = len(model.train.meshes)
        static = np.concatenate([np.zeros(n_par), stage_mesh_forces(model, q)[:, 0]])
        first_mesh_row = 3 * len(model.config.gears)
        path = RingTransferPath(model, self.sensor_channel_specs, self.n_ideal, lambda k: first_mesh_row + k, static,
                                self.shaft_names)
        return path if path else None

    def _system(self, speed: float):
        return self._cache.get(speed)

    def _product(self, sys, active_cols: np.ndarray):
        """(output matrix [published outputs, 2 nz + active + feedback], observation parts) of a system and a set
        of active input columns, cached per system."""
        key = (id(sys), active_cols.tobytes())
        hit = self._products.get(key)
        if hit is not None and hit[0] is sys:
            return hit[1]
        p = self.n_published
        fb = self._fb_cols
        cols = np.concatenate([active_cols, fb]).astype(np.intp)
        CT = np.ascontiguousarray(np.hstack([sys.CZ[:p], sys.D[:p][:, cols]]))
        obs = self._obs_rows
        parts = {
            "CT": CT,
            "CTT": np.ascontiguousarray(CT.T),
            "G": np.ascontiguousarray(sys.Gs[active_cols]),
            "Dobs": np.ascontiguousarray(sys.D[obs][:, active_cols].T),      # [active, obs]
            "cobs": np.ascontiguousarray(sys.CZ[obs]),
            "dfb": np.ascontiguousarray(sys.D[obs][:, fb]),
            "gfb": np.ascontiguousarray(sys.Gs[fb]),
        }
        if len(self._products) > 4 * self._cache.max_systems:
            self._products.clear()
        self._products[key] = (sys, parts)
        return parts

    # -- commands -----------------------------------------------------------------------------------------------
    @property
    def time_s(self) -> float:
        return self.sample_index * self.dt

    @property
    def input_speed_rad_s(self) -> float:
        return self.drive.state(self.sample_index)[0]

    @property
    def faults(self) -> Faults:
        return self._faults

    @property
    def n_modes(self) -> int:
        return len(self.reduced.omega2)

    def set_speed_command(self, rad_s: float, ramp_s: float = 0.0) -> None:
        """From the next sample on the speed command is rad_s (input shaft, signed), reached by a linear ramp over
        ramp_s seconds (0: a step); an ideal drive follows it through its lag and rate limit, a motor drive takes it
        as its speed loop's set-point."""
        if not math.isfinite(rad_s):
            raise ConfigError(f"speed command must be finite, got {rad_s!r}")
        if not (math.isfinite(ramp_s) and ramp_s >= 0):
            raise ConfigError(f"ramp_s must be a finite number >= 0, got {ramp_s!r}")
        self.drive.set_command(self.sample_index, float(rad_s), float(ramp_s))

    @property
    def torque_n_m(self) -> float:
        """The load torque (N m) at the next sample (a ramp in progress included)."""
        return float(self._torque_at(self.sample_index, 1)[0])

    def _torque_at(self, start: int, n: int) -> np.ndarray:
        k0, a, b, m = self._torque
        if m == 0:
            return np.full(n, b)
        x = np.clip((np.arange(start, start + n) - k0) / m, 0.0, 1.0)
        return a + (b - a) * x

    def set_torque_command(self, n_m: float, ramp_s: float = 0.0) -> None:
        """From the next sample on the load torque is n_m (N m), reached by a linear ramp over ramp_s (0: a step)."""
        if not math.isfinite(n_m):
            raise ConfigError(f"torque command must be finite, got {n_m!r}")
        if not (math.isfinite(ramp_s) and ramp_s >= 0):
            raise ConfigError(f"ramp_s must be a finite number >= 0, got {ramp_s!r}")
        m = round(ramp_s / self.dt)
        self._torque = (self.sample_index, self.torque_n_m, float(n_m), m)

    def set_faults(self, faults: Faults | dict) -> None:
        """The complete fault state from the next sample on (docs/engine.md: Faults)."""
        faults = faults if isinstance(faults, Faults) else Faults.from_dict(faults)
        faults = faults.resolved(self.base_model)
        defect_bearings = defect_bearing_names(self.base_model, faults.bearing_defects)     # (planet bearings last)
        if (faults.bearing_stiffness_loss != self._faults.bearing_stiffness_loss
                or defect_bearings != self._defect_bearings):
            # a new reduction: stiffness loss changes the model, a defect bearing adds input columns
            if self._pending is None:   # the state is mapped to the new model at the next step (needs u_k)
                self._pending = (self._sys, self.reduced, self._z.copy())
            self._defect_bearings = defect_bearings
            self._set_reduced(with_bearing_loss(self.base_model, faults))
            self._sys = self._system(self._sys.input_speed_rad_s)
            self._origin = self.sample_index
            self._checked = -1
        if faults.bearing_defects != self._faults.bearing_defects:
            from gear_rig.engine.bearings.defects import BearingDefectSet
            fs = self.settings.sample_rate_hz
            self.bearing_defects = (BearingDefectSet(self.base_model, faults.bearing_defects, fs, self.seed,
                                                     self.shaft_names, previous=self.bearing_defects)
                                    if faults.bearing_defects else None)
            self._load_key = None
            self._load_interval = -1
        self.contact.set_faults(faults)
        self._faults = faults
        self.inputs = InputBuilder(self.model, faults, self.contact.meshes)

    def shaft_speeds_rad_s(self) -> dict:
        w = self.input_speed_rad_s
        return {s: self.model.train.speed_ratio[s] * w for s in self.shaft_names}

    def shaft_angles_rad(self) -> dict:
        phi = self.drive.state(self.sample_index)[2]
        return dict(zip(self.shaft_names, phi.tolist(), strict=True))

    # -- stepping -----------------------------------------------------------------------------------------------
    def _full_u(self, u_active: np.ndarray, cols: np.ndarray, dF: np.ndarray) -> np.ndarray:
        """One sample's input over all columns of the layout (feedback columns = dF)."""
        u = np.zeros(self.reduced.n_inputs)
        u[cols] = u_active
        u[self._fb_cols] = dF
        return u

    def _buffer(self, name: str, shape: tuple[int, int]) -> np.ndarray:
        """A reused C-contiguous float64 work array of at least `shape` (rows may be more: sliced to shape)."""
        buf = self._bufs.get(name)
        size = shape[0] * shape[1]
        if buf is None or buf.size < size:
            buf = self._bufs[name] = np.empty(max(size, 1))
        return buf[:size].reshape(shape)

    def _map_pending(self, u_active: np.ndarray, cols: np.ndarray) -> None:
        """Carry the state across a model change (bearing fault) at this sample (the feedback input of the last
        sample stands in for this one's, which is not known yet)."""
        old_sys, old_reduced, z = self._pending
        u = self._full_u(u_active, cols, self._dF)
        q, dq = old_reduced.to_physical(old_sys.state_at(z, relayout_inputs(u, self.reduced, old_reduced)))
        self._z = self._sys.causal_state(self.reduced.from_physical(q, dq), u)
        self._pending = None

    def _dynamics(self, u: np.ndarray, cols: np.ndarray, speed: np.ndarray, theta: np.ndarray,
                  data: np.ndarray) -> None:
        """Published outputs (ideal channels, then sensors through the sensor chain) for inputs u[n, active
        columns] into data[n, first_dynamic:]; advances the state."""
        st = self.settings
        S = st.schedule_interval_samples
        total = u.shape[0]
        contact = self.contact
        nmc = contact.n_meshes
        if self._pending is not None:
            self._map_pending(u[0], cols)
        # the outputs of a chunk (a matrix product and the sensor chain) run on a second thread while the next
        # chunk is scanned; two sets of chunk buffers alternate (gear_rig/engine/core/pipeline.py)
        pool = output_pool() if self.output_thread and total > CHUNK_SAMPLES // 2 else None
        futures = [None, None]
        slot = 0
        pos = 0
        done = False
        try:
            while pos < total:
                absolute = self.sample_index + pos
                rel = absolute - self._origin
                if rel % S == 0 and absolute > self._checked:
                    self._checked = absolute
                    if abs(speed[pos] - self._sys.input_speed_rad_s) > self.speed_spacing_rad_s:
                        new = self._system(speed[pos])
                        ufull = self._full_u(u[pos], cols, self._dF)
                        self._z = new.causal_state(self._sys.state_at(self._z, ufull), ufull)
                        self._sys = new
                    trend = speed[-1] - speed[0]
                    if trend:   # speeding up or slowing down: have the next grid system built ahead of time
                        self._cache.prefetch(self._sys.input_speed_rad_s + math.copysign(self.speed_spacing_rad_s,
                                                                                           trend))
                sys = self._sys
                end = min(total, pos + S - rel % S, pos + CHUNK_SAMPLES)
                n = end - pos
                parts = self._product(sys, cols)
                nz2 = 2 * sys.n_states
                na = len(cols)
                if futures[slot] is not None:       # the chunk that last used this slot's buffers is done
                    futures[slot].result()
                    futures[slot] = None
                X = self._buffer(f"X{slot}", (n, nz2 + na + nmc))
                X[:, nz2:nz2 + na] = u[pos:end]
                W = self._buffer("W", (n, nz2))
                np.matmul(X[:, nz2:nz2 + na], parts["G"], out=W)
                if nmc:
                    Pobs = self._buffer("P", (n, 2 * nmc))
                    np.matmul(X[:, nz2:nz2 + na], parts["Dobs"], out=Pobs)
                    dF = self._buffer("dF", (n, nmc))
                    F = self._buffer(f"F{slot}", (n, nmc))
                    delta, ddelta = contact.delta_views(u[pos:end], cols, self.reduced.layout)
                    contact.scan(sys, parts, W, Pobs, theta[pos:end], delta, ddelta, self._z, self._dF, self._active,
                                 X, dF, F, self.contact_stats)
                    X[:, nz2 + na:] = dF
                elif jit.HAVE_NUMBA:
                    kernels.scan(sys.lam_re, sys.lam_im, W, self._z, X)
                else:
                    self._numpy_scan(sys, W, X)
                if pool is not None:
                    futures[slot] = pool.submit(self._outputs, X, F if nmc else None, parts, data, pos, end, slot)
                else:
                    self._outputs(X, F if nmc else None, parts, data, pos, end, slot)
                slot = 1 - slot
                pos = end
            done = True
        finally:     # never leave the worker writing into this block's buffers after we return or raise
            pending = [f for f in futures if f is not None]
            concurrent.futures.wait(pending)
            if done:
                for f in pending:
                    f.result()

    def _outputs(self, X: np.ndarray, F: np.ndarray | None, parts: dict, data: np.ndarray, pos: int, end: int,
                 slot: int) -> None:
        """The published outputs of one chunk from its states X (and contact forces F) into data[pos:end]: ideal
        channels, the sensor chain, the encoders' twist rows. Chunks must come in order (the chain has state)."""
        Y = self._buffer(f"Y{slot}", (end - pos, self.n_published))
        np.matmul(X, parts["CTT"], out=Y)
        f = self.first_dynamic
        if F is not None:   # contact meshes: the tooth force of the contact law (exactly zero when the teeth separate)
            Y[:, self._mesh_force_rows] = F
        if self.transfer is not None:       # planetary ring sensors: the planets' passing (sensors/transfer_path.py)
            self.transfer.apply(Y, self._block_phi[pos:end], self._block_load[pos:end])
        data[pos:end, f:f + self.n_ideal] = Y[:, :self.n_ideal]
        if self.n_sensor_rows:
            self.chain.process_rows(Y, self.n_ideal, data[pos:end], f + self.n_ideal)
        if self.n_encoder_rows:
            e0 = self.n_ideal + self.n_sensor_rows
            self._twist[pos:end] = Y[:, e0:e0 + self.n_encoder_rows]

    def _bearing_defect_forces(self, phi: np.ndarray, speed: np.ndarray, direction: np.ndarray,
                               out: np.ndarray) -> None:
        """The localized bearing defects' impact forces of this block into out[n, 2 x defect bearings] (on the
        shaft; the input matrix puts the reaction on the housing). The load zone follows the static load of the
        commanded load torque (gear_rig/engine/bearings/loads.py), updated at fixed sample indices (multiples of
        LOAD_ZONE_SAMPLES), so a run gives the same impacts however it is cut into blocks."""
        k0, n = self.sample_index, len(speed)
        speeds = speed[:, None] * self.drive.ratios[None, :]
        pos = 0
        while pos < n:
            interval = (k0 + pos) // LOAD_ZONE_SAMPLES
            end = min(n, (interval + 1) * LOAD_ZONE_SAMPLES - k0)
            if interval != self._load_interval:     # this interval's first sample: blocks are consecutive
                self._load_interval = interval
                load = float(self._torque_at(interval * LOAD_ZONE_SAMPLES, 1)[0] * direction[pos])
                if load != self._load_key:
                    self.bearing_defects.set_loads(self.bearing_loads.load(load))
                    self._load_key = load
            out[pos:end] = self.bearing_defects.step(phi[pos:end], speeds[pos:end]).reshape(end - pos, -1)
            pos = end

    def _drive_channels(self, data: np.ndarray, phi: np.ndarray, speed: np.ndarray) -> None:
        """Motor and load torque (kind motor) and the encoders' channels of this block."""
        c = self.extra_first
        if self.controlled:
            data[:, c] = self.drive.motor_torque
            data[:, c + 1] = self.drive.load_torque
            c += 2
        ratios = self.drive.ratios
        for i, (enc, s) in enumerate(self.encoders):
            angle = phi[:, s] + self._twist[:, 2 * i]
            rate = speed * ratios[s] + self._twist[:, 2 * i + 1]
            block = enc.step(angle, rate)
            cols = [j for j, (q, _) in enumerate(ENCODER_CHANNELS) if q != "index" or enc.spec.index]
            data[:, c:c + len(cols)] = block.samples[:, cols]
            c += len(cols)

    def _numpy_scan(self, sys, W: np.ndarray, X: np.ndarray) -> None:
        """The linear scan without numba: the grouped numpy recursion of gear_rig.engine.core.scan."""
        nz = sys.n_states
        n = W.shape[0]
        G = 64
        full = n // G
        lam = sys.lam
        z = self._z[:nz] + 1j * self._z[nz:]
        if full:
            sc = Scanner(lam, G)
            w = W[:full * G, :nz] + 1j * W[:full * G, nz:]
            zs = np.empty((full, G, nz), dtype=complex)
            starts = sc.run(z, w.reshape(full, G, nz), zs)
            zs = zs.reshape(full * G, nz)
            X[:full * G, :nz], X[:full * G, nz:2 * nz] = zs.real, zs.imag
            z = starts[full]
        for k in range(full * G, n):
            X[k, :nz], X[k, nz:2 * nz] = z.real, z.imag
            z = lam * z + (W[k, :nz] + 1j * W[k, nz:])
        self._z = split(z)

    def step(self, n_samples: int) -> Block:
        """The next n_samples samples of every channel (data may view a reused buffer)."""
        n = int(n_samples)
        if n < 1:
            raise ValueError(f"n_samples must be >= 1, got {n_samples!r}")
        k = self.sample_index
        ns = len(self.shaft_names)
        if self._buf.shape[0] < n:
            self._buf = np.empty((n, len(self.channels)))
        data = self._buf[:n]
        phi = np.empty((n, ns))
        theta = np.empty((n, self.contact.n_meshes))
        cos, sin = self._buffer("cos", (n, ns)), self._buffer("sin", (n, ns))
        torque = self._torque_at(k, n)
        if self.controlled:    # the rigid motion under the speed loop; the actual load torque (fluctuation, terms)
            speed, accel = self.drive.samples(k, n, phi, theta, cos, sin, load_torque=torque)
            torque = self.drive.load_torque
            direction = self.drive.direction
        else:
            speed, accel = self.drive.samples(k, n, phi, theta, cos, sin)
            direction = np.sign(speed)
            direction[direction == 0] = self.direction0
        base = self.inputs.active_columns(self.reduced.layout, torque)
        cols = np.concatenate([base, self._bearing_cols]) if self.bearing_defects is not None else base
        u = self._buffer("U", (n, len(cols)))
        self.inputs.build_fast(speed, accel, phi, cos, sin, torque, direction, u[:, :len(base)], base)
        if self.bearing_defects is not None:
            self._bearing_defect_forces(phi, speed, direction, u[:, len(base):])
        if not self._started:
            self._started = True
            if self.settings.start_at_equilibrium:      # (bearing impacts are transients: not in the start state)
                self._z, self._dF, mus, y = steady_start(self, float(speed[0]), float(accel[0]), phi[0],
                                                         float(direction[0]), base, float(torque[0]))
                self._pending = None    # a bearing fault set before the first step: self._sys is its model already
                self.chain.start_filters_steady(mus, y[:, self.n_ideal:self.n_published])
        if self.n_encoder_rows:
            self._twist = self._buffer("twist", (n, self.n_encoder_rows))
        if self.transfer is not None:
            self._block_phi, self._block_load = phi, torque * direction
        self._dynamics(u, cols, speed, theta, data)
        self._drive_channels(data, phi, speed)
        data[:, 0] = (k + np.arange(n)) * self.dt
        ratios = self.drive.ratios
        np.multiply(speed[:, None], ratios[None, :], out=data[:, 1:1 + ns])
        data[:, 1 + ns:1 + 2 * ns] = phi
        ppr = self.settings.tacho_pulses_per_rev
        data[:, 1 + 2 * ns] = (np.mod(phi[:, self.tacho_shaft] * (ppr / (2 * math.pi)), 1.0) < 0.5)
        self.sample_index = k + n
        return Block(k, data, self.channels)
