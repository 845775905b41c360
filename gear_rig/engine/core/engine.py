"""The real-time time-domain engine: drive kinematics -> inputs -> reduced discrete dynamics (per-sample kernel with
the mesh-contact feedback) -> outputs (one BLAS product) -> sensors -> blocks. The output stage and the bearings'
forces are parts of the class in modules of their own (gear_rig/engine/core/output_stage.py, bearing_forces.py).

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
from gear_rig.engine.bearings.emission import BearingEmission
from gear_rig.engine.bearings.loads import BearingLoads
from gear_rig.engine.core import kernels, shared
from gear_rig.engine.core.bearing_forces import BearingForceStage
from gear_rig.engine.core.columns import drive_columns, kinematic_columns
from gear_rig.engine.core.inputs import InputBuilder
from gear_rig.engine.core.output_stage import OutputStage
from gear_rig.engine.core.outputs import build_outputs
from gear_rig.engine.core.pipeline import output_pool
from gear_rig.engine.core.products import ProductPlan, make_plan, product_parts
from gear_rig.engine.core.reduction import relayout_inputs, rigid_inertia_kg_m2
from gear_rig.engine.core.scan import numpy_scan
from gear_rig.engine.core.schedule import SystemCache, auto_spacing_rad_s
from gear_rig.engine.core.selection import select
from gear_rig.engine.core.start_state import harmonic_index, steady_start
from gear_rig.engine.core.unit import UnitDay
from gear_rig.engine.drive.ideal import Drive
from gear_rig.engine.faults import Faults
from gear_rig.engine.faults.bearing import defect_bearing_names
from gear_rig.engine.mesh.contact import MeshContact
from gear_rig.engine.mesh.friction import MeshFriction
from gear_rig.engine.sensors.chain import SensorChain
from gear_rig.errors import ConfigError

CHUNK_SAMPLES = 512     # samples per kernel call and output product (keeps the work arrays in cache)


class Engine(OutputStage, BearingForceStage):
    """See docs/engine.md ("Engine API"). Speeds in rad/s (input shaft, signed), torque in N m, time in s."""

    def __init__(self, model, settings: EngineSettings | None = None, seed: int = 0):
        jit.warn_if_slow()
        self.settings = settings or EngineSettings()
        st = self.settings
        self.unit = UnitDay(model, st, seed)        # the instance and its day (docs/variability.md)
        geometry_model, model = model, self.unit.model     # (the same gears: the mesh tables are shared by both)
        self.base_model = model
        speed0 = st.initial_speed_rad_s * self.unit.speed_offset()
        torque0 = st.initial_torque_n_m * (float(self.unit.load_factor(0, 1)[0]) if self.unit.varies_load else 1.0)
        self.dt = 1.0 / st.sample_rate_hz
        self.sensors = st.sensors if st.sensors is not None else default_sensors(model, st.sample_rate_hz)
        cfg = model.config
        self.shaft_names = [s.name for s in cfg.shafts]
        self.tacho_shaft = self.shaft_names.index(st.tacho_shaft or cfg.drive.shaft)
        self.direction0 = float(cfg.drive.direction)
        self._seed = seed
        self.output_thread = True       # a chunk's outputs on the second core (gear_rig/engine/core/pipeline.py)
        self.contact = MeshContact(geometry_model, st, self.shaft_names)
        ratios = [model.train.speed_ratio[s] for s in self.shaft_names]
        self.controlled = cfg.drive.kind == "motor"
        if self.controlled:
            from gear_rig.engine.drive.controlled import ControlledDrive
            from gear_rig.model.excitation import load_shaft
            s_load = (cfg.drive.load.shaft if cfg.drive.load is not None and cfg.drive.load.shaft
                      else load_shaft(model))
            self.drive = ControlledDrive(cfg.drive, ratios, st.sample_rate_hz, rigid_inertia_kg_m2(model),
                                         model.train.speed_ratio[s_load], self.shaft_names.index(s_load),
                                         speed0, torque0, self.direction0,
                                         np.random.SeedSequence(seed, spawn_key=(12, 0)),
                                         phase_rates=self.contact.phase_rates, phase_periods=self.contact.phase_periods,
                                         phase_offsets=self.contact.phase_offsets,
                                         input_shaft=self.shaft_names.index(cfg.drive.shaft),
                                         command_rad_s=st.initial_speed_rad_s)
            if self.unit.varies_speed:      # the set point the run holds: the command times the run's factor
                self.drive.setpoint_factor = self.unit.speed_factor
        else:
            self.drive = Drive(ratios, st.sample_rate_hz, st.motor_time_constant_s, st.max_accel_rad_s2,
                               speed0, phase_rates=self.contact.phase_rates,
                               phase_periods=self.contact.phase_periods, phase_offsets=self.contact.phase_offsets)
            self.drive.command = speed0
        self._torque = (0, float(st.initial_torque_n_m), float(st.initial_torque_n_m), 0)  # (k0, from, to, samples)
        layout = build_outputs(model, st, self.sensors, self.shaft_names, self.contact.meshes, self.controlled, seed)
        self.output_rows, self.all_channels = layout.rows, layout.channels
        self.n_ideal, self.n_sensor_rows, self.n_encoder_rows = layout.n_ideal, layout.n_sensor_rows, \
            layout.n_encoder_rows
        self.n_published, self.first_dynamic = layout.n_published, layout.first_dynamic
        self.sensor_channel_specs, self.encoders = layout.sensor_channel_specs, layout.encoders
        # outputs on demand (gear_rig/engine/core/selection.py): only the channels asked for are computed
        self.selection = sel = select(layout, st.channels, len(self.shaft_names), self.controlled)
        self.channels = sel.channels
        self._plan = make_plan(sel, layout.n_ideal, layout.n_sensor_rows, [e[0] for e in sel.encoders])
        # every published row in layout order, for a transfer path (planetary ring sensors: `_transfer_rows`)
        self._full_plan = ProductPlan(np.arange(layout.n_published, dtype=np.intp), np.arange(layout.n_ideal),
                                      np.zeros(0, dtype=np.intp), layout.n_ideal)
        self._mesh_force_rows = layout.mesh_force_rows
        self.chain = SensorChain(self.sensor_channel_specs, st.sample_rate_hz, seed, keep=sel.sensor_rows)
        self._faults = Faults()
        self._coupling, self._couplings = self.unit.coupling_for(self.base_model, self._faults, self.shaft_names)
        self.inputs = InputBuilder(model, self._faults, self.contact.meshes,
                                   residual_unbalance=self.unit.instance.unbalance, coupling=self._coupling)
        self.runout = self.unit.probe_runout(model, self.sensor_channel_specs, self.shaft_names)
        self._runout_y = self._runout_kept = None       # the kept probe rows' columns in a chunk's products
        if self.runout is not None:
            where = {int(r): j for j, r in enumerate(sel.sensor_rows)}
            kept = [j for j, r in enumerate(self.runout.rows) if int(r) in where]
            if kept:
                self._runout_kept = np.asarray(kept, dtype=np.intp)
                self._runout_y = self._plan.sensor_y0 + np.array([where[int(self.runout.rows[j])] for j in kept],
                                                                 dtype=np.intp)
        self.mesh_conditions = self.unit.mesh_conditions(model, self.contact.meshes)
        if self.mesh_conditions is not None:
            self.contact.set_conditions(*self.mesh_conditions.at(0))
        self.seed = seed
        # bearings with force columns: every rolling-element bearing when the healthy emission is on (its
        # varying compliance, waviness and roughness: gear_rig/engine/bearings/emission.py), else the defective ones
        self._emitting = (tuple(b.name for b in cfg.bearings if b.rolling_elements is not None)
                          if st.bearing_emission else ())
        self._defect_bearings: tuple[str, ...] = self._emitting
        self._corrected_bearings: tuple[str, ...] = ()      # with a localized defect: static correction too
        self.bearing_emission = (BearingEmission(model, self._emitting, st.sample_rate_hz, st.instance_seed, seed,
                                                 self.shaft_names) if self._emitting else None)
        self.bearing_defects = None          # BearingDefectSet of the faults' localized bearing defects
        self.friction = (MeshFriction(model, self.contact.tables, st.sample_rate_hz, seed)   # the teeth's friction
                         if st.mesh_friction and any(t.model == 1 and t.mesh < len(model.train.meshes)
                                                     for t in self.contact.tables) else None)
        self._friction_meshes: tuple[int, ...] = self.friction.meshes if self.friction is not None else ()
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
        self._views: dict = {}
        self._products: dict = {}

    # -- set-up -------------------------------------------------------------------------------------------------
    def _set_reduced(self, model) -> None:
        st = self.settings
        self.model = model
        self.reduced = shared.reduction(model, st.cutoff_hz, self.output_rows, st.motor_node, st.load_node,
                                        self._defect_bearings, self._couplings, self._friction_meshes,
                                        self._corrected_bearings)
        lay = self.reduced.layout
        self.bearing_loads = (shared.bearing_loads(self.reduced, self._defect_bearings, lambda: BearingLoads(
            model, self.reduced.B[:, lay.slices["torque"].start], self._defect_bearings))
                              if self._defect_bearings else None)
        self._load_key = None
        self._load_interval = -1
        spacing = st.speed_tolerance_rad_s
        if spacing is None:
            spacing = shared.spacing(self.reduced, st.schedule_probe_speed_rad_s, auto_spacing_rad_s)
        self.speed_spacing_rad_s = spacing
        # a fixed tolerance keeps the grid at multiples of it (the engine before the error-controlled grid did so)
        origin = 0.0 if st.speed_tolerance_rad_s is not None else st.initial_speed_rad_s
        if getattr(self, "_cache", None) is not None:
            self._cache.close()
        self._cache = SystemCache(self.reduced, self.dt, spacing, st.max_cached_systems, origin)
        self._products = {}
        self._fb_cols = self.contact.feedback_columns(lay)
        self._bearing_cols = lay.columns(["bearing"])
        self._friction_cols = lay.columns(["friction"])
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
        """(the output product's coefficient groups over [2 nz + active + feedback] for the kept rows, observation
        parts) of a system and a set of active input columns, cached per system."""
        key = (id(sys), active_cols.tobytes())
        hit = self._products.get(key)
        if hit is not None and hit[0] is sys:
            return hit[1]
        fb = self._fb_cols
        cols = np.concatenate([active_cols, fb]).astype(np.intp)
        obs = self._obs_rows
        parts = {
            **product_parts(self._plan, sys.CZ, sys.D, cols),
            **({"full": product_parts(self._full_plan, sys.CZ, sys.D, cols)} if self.transfer is not None else {}),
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
        if not self.controlled:     # an ideal drive holds the run's set-point offset (a motor drive: its loop)
            rad_s = rad_s * self.unit.speed_offset()
        self.drive.set_command(self.sample_index, float(rad_s), float(ramp_s))
        if abs(rad_s - self._sys.input_speed_rad_s) > self.speed_spacing_rad_s:
            self._cache.prefetch_path(self._sys.input_speed_rad_s, float(rad_s))    # the run-up's systems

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

    @property
    def has_tooth_tables(self) -> bool:
        """True if a tooth fault change rebuilds tooth-pair tables (a contact mesh with tooth stiffness tables). They
        may be built elsewhere (another process) with gear_rig.engine.mesh.tables.build_mesh_tables on this engine's
        model and settings, and handed to set_faults."""
        return any(t.model == 1 for t in self.contact.tables)

    def set_faults(self, faults: Faults | dict, mesh_tables=None, resolved: bool = False) -> None:
        """The complete fault state from the next sample on (docs/engine.md: Faults). mesh_tables: the contact
        meshes' tables of these faults and their stacked kernel arrays, (tables, stack_tables(tables)), built
        beforehand by build_mesh_tables(model, settings, resolved faults) (None: built here). resolved: `faults` is
        already `Faults.resolved(model)` of this engine's model (its checks ran there), so it is not resolved again."""
        faults = faults if isinstance(faults, Faults) else Faults.from_dict(faults)
        if not resolved:
            faults = faults.resolved(self.base_model)
        corrected = defect_bearing_names(self.base_model, faults.bearing_defects)     # (planet bearings last)
        rig_bearings = tuple(b.name for b in self.base_model.config.bearings)
        defect_bearings = tuple(b for b in rig_bearings if b in self._emitting or b in corrected) + tuple(
            b for b in corrected if b not in rig_bearings)
        coupling, couplings = self.unit.coupling_for(self.base_model, faults, self.shaft_names)
        if (faults.bearing_stiffness_loss != self._faults.bearing_stiffness_loss
                or defect_bearings != self._defect_bearings or corrected != self._corrected_bearings
                or couplings != self._couplings):
            # a new reduction: stiffness loss changes the model, a defect bearing adds input columns
            if self._pending is None:   # the state is mapped to the new model at the next step (needs u_k)
                self._pending = (self._sys, self.reduced, self._z.copy())
            self._defect_bearings, self._corrected_bearings = defect_bearings, corrected
            self._couplings = couplings
            self._set_reduced(shared.worn_model(self.base_model, faults))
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
        self.contact.set_faults(faults, *(mesh_tables or (None, None)))
        self._faults = faults
        self._coupling = coupling
        self.inputs = InputBuilder(self.model, faults, self.contact.meshes,
                                   residual_unbalance=self.unit.instance.unbalance, coupling=coupling)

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

    def _map_pending(self, u_active: np.ndarray, cols: np.ndarray) -> None:
        """Carry the state across a model change (bearing fault) at this sample (the feedback input of the last
        sample stands in for this one's, which is not known yet)."""
        old_sys, old_reduced, z = self._pending
        u = self._full_u(u_active, cols, self._dF)
        q, dq = old_reduced.to_physical(old_sys.state_at(z, relayout_inputs(u, self.reduced, old_reduced)))
        self._z = self._sys.causal_state(self.reduced.from_physical(q, dq), u)
        self._pending = None

    def _plan_chunks(self, speed: np.ndarray, total: int) -> list:
        """The block's chunks [(start, end, system, previous system or None)]: cut at the schedule's check points
        (multiples of schedule_interval_samples from the origin, where the system changes if the speed has left
        its grid point) and after CHUNK_SAMPLES; builds (or has built ahead) the systems they need."""
        S = self.settings.schedule_interval_samples
        sys, plan, pos = self._sys, [], 0
        trend = speed[-1] - speed[0]
        while pos < total:
            absolute = self.sample_index + pos
            rel = absolute - self._origin
            switch = None
            if rel % S == 0 and absolute > self._checked:
                self._checked = absolute
                if abs(speed[pos] - sys.input_speed_rad_s) > self.speed_spacing_rad_s:
                    switch, sys = sys, self._system(speed[pos])
                if trend:   # speeding up or slowing down: have the next grid system built ahead of time
                    self._cache.prefetch(sys.input_speed_rad_s + math.copysign(self.speed_spacing_rad_s, trend))
            end = min(total, pos + S - rel % S, pos + CHUNK_SAMPLES)
            if self.mesh_conditions is not None:     # a chunk ends where the day's mesh conditions change
                end = min(end, pos + self.mesh_conditions.next_update(absolute) - absolute)
            plan.append((pos, end, sys, switch))
            pos = end
        return plan

    def _dynamics(self, u: np.ndarray, cols: np.ndarray, speed: np.ndarray, theta: np.ndarray,
                  data: np.ndarray) -> None:
        """The kept outputs (ideal channels, sensors through the sensor chain) for inputs u[n, active columns] into
        data; advances the state. The outputs of a chunk (the product, the sensor chain) run on a second thread while
        the next chunk is scanned (gear_rig/engine/core/pipeline.py); when they are light (few channels) that thread
        also computes the chunks' input products W = u G two chunks ahead, so the scan thread only scans."""
        total = u.shape[0]
        contact = self.contact
        nmc = contact.n_meshes
        if self._pending is not None:
            self._map_pending(u[0], cols)
        plan = self._plan_chunks(speed, total)
        parts = {sys: self._product(sys, cols) for sys in {c[2] for c in plan}}
        pool = output_pool() if self.output_thread and total > CHUNK_SAMPLES // 2 else None
        ahead = pool is not None and self._light_outputs()
        bufs = [self._chunk_buffers(i % 2, i % 3, end - pos, 2 * sys.n_states, len(cols), nmc)
                for i, (pos, end, sys, _) in enumerate(plan)]
        if nmc:
            delta, ddelta = contact.delta_views(u, cols, self.reduced.layout)

        def inputs(i):      # chunk i's input columns into X, and its W = u G and observed inputs u Dobs
            pos, end, sys, _ = plan[i]
            X, XU, XF, W, Pobs, dF, F = bufs[i]
            XU[:] = u[pos:end]
            np.matmul(XU, parts[sys]["G"], out=W)
            if nmc:
                np.matmul(XU, parts[sys]["Dobs"], out=Pobs)

        futures = {}        # chunk -> its outputs' future, ("w", chunk) -> its inputs' future
        done = False
        try:
            if ahead:
                for i in range(min(2, len(plan))):
                    futures["w", i] = pool.submit(inputs, i)
            for i, (pos, end, sys, switch) in enumerate(plan):
                X, XU, XF, W, Pobs, dF, F = bufs[i]
                if switch is not None:      # the state at this sample in the new system's coordinates
                    ufull = self._full_u(u[pos], cols, self._dF)
                    self._z = sys.causal_state(switch.state_at(self._z, ufull), ufull)
                    self._sys = sys
                if i >= 2 and futures.get(i - 2) is not None:   # the chunk that last used these X buffers is done
                    futures.pop(i - 2).result()
                if ahead:
                    futures.pop(("w", i)).result()
                else:
                    inputs(i)
                mc = self.mesh_conditions
                if mc is not None and mc.due(self.sample_index + pos):     # the day's mesh conditions
                    contact.set_conditions(*mc.at(self.sample_index + pos))
                if nmc:
                    contact.scan(sys, parts[sys], W, Pobs, theta[pos:end], delta[pos:end], ddelta[pos:end], self._z,
                                 self._dF, self._active, X, dF, F, self.contact_stats)
                    XF[:] = dF
                elif jit.HAVE_NUMBA:
                    kernels.scan(sys.lam_re, sys.lam_im, W, self._z, X)
                else:       # without numba: the grouped numpy recursion of gear_rig.engine.core.scan
                    self._z = numpy_scan(sys, W, X, self._z)
                if pool is not None:
                    futures[i] = pool.submit(self._outputs, X, F if nmc else None, parts[sys], data, pos, end,
                                             i % 2)
                    if ahead and i + 2 < len(plan):
                        futures["w", i + 2] = pool.submit(inputs, i + 2)
                else:
                    self._outputs(X, F if nmc else None, parts[sys], data, pos, end, i % 2)
            done = True
        finally:     # never leave the worker writing into this block's buffers after we return or raise
            if futures:
                pending = list(futures.values())
                concurrent.futures.wait(pending)
                if done:
                    for f in pending:
                        f.result()

    def _steady_start(self, speed: float, accel: float, phi: np.ndarray, direction: float, cols: np.ndarray,
                      torque: float) -> tuple:
        """`steady_start` (gear_rig/engine/core/start_state.py) of the current system at these first-sample inputs,
        shared by the engines of this model at the same operating point (gear_rig/engine/core/shared.py)."""
        st = self.settings
        key = (self._sys, speed, accel, phi.tobytes(), direction, cols.tobytes(), torque,
               repr(self._faults.to_dict()), st.mesh_physics, st.mesh_fluctuation, st.tooth_errors, st.contact_loss,
               st.bearing_emission, st.mesh_friction, st.instance_seed,
               self.unit.variability is not None and self.seed)    # the unit and its day
        return shared.start_state(self.model, key,
                                  lambda: steady_start(self, speed, accel, phi, direction, cols, torque))

    def step(self, n_samples: int) -> Block:
        """The next n_samples samples of the kept channels (data may view a reused buffer)."""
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
        if self.unit.varies_load:           # the load the run holds: the command times the run's factor
            torque = torque * self.unit.load_factor(k, n)
        if self.controlled:    # the rigid motion under the speed loop; the actual load torque (fluctuation, terms)
            speed, accel = self.drive.samples(k, n, phi, theta, cos, sin, load_torque=torque)
            torque = self.drive.load_torque
            direction = self.drive.direction
        else:
            speed, accel = self.drive.samples(k, n, phi, theta, cos, sin)
            direction = np.sign(speed)
            direction[direction == 0] = self.direction0
        base = self.inputs.active_columns(self.reduced.layout, torque)
        forced = self.bearing_defects is not None or self.bearing_emission is not None
        cols = np.concatenate([base] + ([self._bearing_cols] if forced else [])
                              + ([self._friction_cols] if self.friction is not None else []))
        u = self._buffer("U", (n, len(cols)))
        nb = len(self._bearing_cols) if forced else 0
        # the bearings' forces (emission, defects) on the output thread while this one builds the other inputs:
        # they fill disjoint columns of u from the same kinematics (their kernels release the GIL)
        pool = output_pool() if forced and self.output_thread and n > CHUNK_SAMPLES // 2 else None
        bearings = (pool.submit(self._bearing_defect_forces, phi, speed, direction, u[:, len(base):len(base) + nb])
                    if pool is not None else None)
        try:
            self.inputs.build_fast(speed, accel, phi, cos, sin, torque, direction, u[:, :len(base)], base)
            if forced and bearings is None:
                self._bearing_defect_forces(phi, speed, direction, u[:, len(base):len(base) + nb])
            if self.friction is not None:
                self.friction.signals(theta, speed, np.broadcast_to(torque, speed.shape), u[:, len(base) + nb:])
        finally:
            if bearings is not None:
                bearings.result()
        if not self._started:
            self._started = True
            if self.settings.start_at_equilibrium:      # (bearing impacts are transients: not in the start state)
                self._z, self._dF, mus, y = self._steady_start(float(speed[0]), float(accel[0]), phi[0],
                                                               float(direction[0]), base, float(torque[0]))
                self._pending = None    # a bearing fault set before the first step: self._sys is its model already
                sensor_y = y[:, self.n_ideal:self.n_published]
                if self.runout is not None:     # the probe tracks' runout is periodic in the shaft angles too
                    sensor_y = sensor_y.copy()  # (y may be a start state shared with other engines)
                    self.runout.add_steady(sensor_y, phi[0], harmonic_index)
                self.chain.start_filters_steady(mus, sensor_y[:, self.selection.sensor_rows])
        self._twist = self._buffer("twist", (n, len(self._plan.twist_y))) if len(self._plan.twist_y) else None
        if self._runout_y is not None:
            self._runout = self.runout.values(phi, self._buffer("runout", (n, len(self.runout.rows))))
        if self.transfer is not None:
            self._block_phi, self._block_load = phi, torque * direction
        self._dynamics(u, cols, speed, theta, data)
        drive_columns(self.selection, data, self.drive, self.encoders, self._twist, phi, speed)
        kinematic_columns(self.selection, data, k, self.dt, speed, self.drive.ratios, phi, self.tacho_shaft,
                          self.settings.tacho_pulses_per_rev)
        self.sample_index = k + n
        return Block(k, data, self.channels)
