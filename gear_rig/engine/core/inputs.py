"""Input signals u[sample, input] of `ReducedModel.B` from the drive kinematics, load torque and faults.

Unbalance of every rigid body (config eccentricity plus added-unbalance faults) at its shaft's angle; mesh
displacement excitation per mesh (geometric TE harmonics at the mesh phase, eccentricity, loaded TE from the
load torque and Mesh.stiffness_ratio_pp: `gear_rig.model.excitation`'s formulas) for meshes without a contact model,
plus the legacy additive tooth-defect pulses of such meshes (a mesh with a contact model carries its tooth damage as
geometry: gear_rig/engine/mesh/contact.py).

Legacy tooth defect on tooth j of gear g (linear meshes only): the tooth sits at angle phi_g + 2 pi j / z; it is in
mesh k while that angle is within half a window of the direction from g's centre to its mate (the mesh azimuth, +pi
for the driven gear). The window is a Hann pulse 1.5 tooth pitches wide. Its amplitude adds to delta_k:
  crack: severity x (|F0| / k + 1 um),  chip: severity x (0.5 |F0| / k + 10 um)
with F0 the mean mesh force of the load torque. Defect pulses enter delta only (no damping path).

Only the input groups in use are built (`active_columns`): unbalance of the bodies that have one, delta/ddelta when
some mesh has a displacement excitation, torque and acceleration always, and a misaligned coupling's signals (the
`coupling` group: T, T cos 2 phi, T sin 2 phi at the coupling shaft's angle phi, with T the input torque the load
takes, |r_load| x load torque x direction; the loads' patterns are in the input matrix,
`gear_rig.model.coupling_misalignment.load_patterns`).
An instance's residual unbalance (gear_rig/model/variability/unbalance.py) adds to the bodies' unbalance as an added
unbalance does.
"""

from __future__ import annotations

import math

import numpy as np

from gear_rig.engine.base import jit
from gear_rig.engine.core import kernels
from gear_rig.engine.faults import Faults
from gear_rig.model.excitation import mesh_excitations

WINDOW_PITCHES = 1.5
GEOMETRIC_DEPTH_M = {"crack": 1e-6, "chip": 10e-6}
LOAD_FACTOR = {"crack": 1.0, "chip": 0.5}


class InputBuilder:
    """Builds the active columns of u for blocks of samples into a preallocated buffer."""

    def __init__(self, model, faults: Faults, contact_meshes=(), extra_eccentricity=None, residual_unbalance=(),
                 coupling=None):
        cfg = model.config
        self.shafts = [s.name for s in cfg.shafts]
        bodies = cfg.rigid_bodies
        self.body_shaft = np.array([self.shafts.index(b.shaft) for b in bodies])
        self.body_ratio = np.array([model.train.speed_ratio[b.shaft] for b in bodies])
        ue = np.array([b.mass_kg * b.eccentricity_m * np.exp(1j * b.eccentricity_phase_rad) for b in bodies])
        names = [b.name for b in bodies]
        for f in faults.added_unbalance:
            ue[names.index(f.body)] += f.unbalance_g_mm * 1e-6 * np.exp(1j * math.radians(f.phase_deg))
        for r in residual_unbalance:
            ue[names.index(r.body)] += r.unbalance_kg_m * np.exp(1j * r.phase_rad)
        # coupling: (shaft index, Misalignment, input torque per N m of load torque) of the misaligned coupling
        self.coupling = coupling if coupling is not None and not coupling[1].is_zero else None
        self.ue = ue
        self.active = np.flatnonzero(ue != 0)         # bodies with an unbalance (the others' force is zero)
        self.active_shaft = self.body_shaft[self.active]
        self.active_ratio = self.body_ratio[self.active]
        self.active_ue = ue[self.active]
        self.meshes = mesh_excitations(model)
        self.nb, self.nm = len(bodies), len(self.meshes)
        self.contact_meshes = set(contact_meshes)
        self.mesh_shaft = [self.shafts.index(cfg.gear(m.driving_gear).shaft) for m in model.train.meshes]
        self.ecc = [[(self.shafts.index(cfg.gear(g.name).shaft), g) for g in m.eccentric_gears] for m in self.meshes]
        if extra_eccentricity:
            for k, extra in extra_eccentricity.items():
                self.ecc[k] = self.ecc[k] + [(self.shafts.index(cfg.gear(g.name).shaft), g) for g in extra]
        self.defects = []
        gear_names = {g.name for g in cfg.gears}
        for d in faults.tooth_defects:
            if d.gear not in gear_names:    # a planetary stage's gear: tooth geometry of its contact meshes only
                continue
            gear = cfg.gear(d.gear)
            for k, m in enumerate(model.train.meshes):
                if (d.gear not in (m.driving_gear, m.driven_gear) or k in self.contact_meshes
                        or d.kind not in GEOMETRIC_DEPTH_M):
                    continue
                centre = m.azimuth_rad + (0.0 if d.gear == m.driving_gear else math.pi)
                amp = d.severity * GEOMETRIC_DEPTH_M[d.kind]
                load = d.severity * LOAD_FACTOR[d.kind] * abs(self.meshes[k].force_per_load_torque_per_m) \
                    / self.meshes[k].stiffness_n_per_m
                self.defects.append((k, self.shafts.index(gear.shaft), 2 * math.pi * d.tooth / gear.teeth - centre,
                                     WINDOW_PITCHES * 2 * math.pi / gear.teeth, amp, load))
        self._delta_any = bool(self.defects) or any(self.ecc) or any(
            m.te_orders or m.stiffness_ratio_pp for m in self.meshes)
        self.n_inputs = 2 * self.nb + 3 * self.nm + 2
        self._kernel_arrays()

    def _kernel_arrays(self) -> None:
        """Flat arrays of the excitation for the compiled `unbalance_and_mesh_inputs`."""
        ms = self.meshes
        self.k_body = (np.asarray(self.active_shaft, dtype=np.int64), np.asarray(self.active_ratio, dtype=float),
                       np.ascontiguousarray(self.active_ue.real), np.ascontiguousarray(self.active_ue.imag))
        te = [sorted(zip(m.te_orders, m.te_amplitudes_m, m.te_phases_rad, strict=True)) for m in ms]
        ecc = self.ecc
        self.k_mesh = (
            np.array(self.mesh_shaft, dtype=np.int64), np.array([m.driving_teeth for m in ms], dtype=float),
            np.array([m.driving_teeth * m.driving_speed_ratio for m in ms], dtype=float),
            np.cumsum([0] + [len(t) for t in te]).astype(np.int64),
            np.array([h[0] for t in te for h in t], dtype=float), np.array([h[1] for t in te for h in t], dtype=float),
            np.array([h[2] for t in te for h in t], dtype=float))
        self.k_ecc = (
            np.cumsum([0] + [len(e) for e in ecc]).astype(np.int64),
            np.array([s for e in ecc for s, _ in e], dtype=np.int64),
            np.array([g.eccentricity_m for e in ecc for _, g in e], dtype=float),
            np.array([g.speed_ratio for e in ecc for _, g in e], dtype=float),
            np.array([math.cos(g.phase_rad) for e in ecc for _, g in e], dtype=float),
            np.array([math.sin(g.phase_rad) for e in ecc for _, g in e], dtype=float),
            np.array([g.a_x for e in ecc for _, g in e], dtype=float),
            np.array([g.a_y for e in ecc for _, g in e], dtype=float))

    def build_fast(self, speed: np.ndarray, accel: np.ndarray, phi: np.ndarray, cos: np.ndarray, sin: np.ndarray,
                   torque_n_m: np.ndarray, direction: np.ndarray, out: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """`build` for the active columns with cos / sin of the shaft angles given (compiled; the legacy defect
        pulses of linear meshes are added with numpy)."""
        if not jit.HAVE_NUMBA:
            return self.build(speed, accel, phi, torque_n_m, direction, out, cols)
        loaded = np.array([(m.force_per_load_torque_per_m / m.stiffness_n_per_m * 0.5 * m.stiffness_ratio_pp)
                           if (m.stiffness_ratio_pp and k not in self.contact_meshes) else 0.0
                           for k, m in enumerate(self.meshes)])      # loaded TE per N m of load torque
        kernels.unbalance_and_mesh_inputs(speed, accel, cos, sin, torque_n_m, direction, *self.k_body, *self.k_mesh,
                                          loaded, *self.k_ecc, phi, self._delta_any, out)
        if self.coupling is not None:
            j = 2 * len(self.active) + (2 * self.nm if self._delta_any else 0) + 2
            self._coupling_loads(cos, sin, torque_n_m, direction, out, j)
        if self.defects:
            j = 2 * len(self.active)
            delta = out[:, j:j + self.nm]
            for k, shaft, offset, width, amp, load in self.defects:
                x = np.mod(phi[:, shaft] + offset + math.pi, 2 * math.pi) - math.pi
                win = np.where(np.abs(x) < 0.5 * width, 0.5 * (1.0 + np.cos(2 * math.pi * x / width)), 0.0)
                delta[:, k] += (amp + load * np.abs(torque_n_m)) * win
        return out

    def active_columns(self, layout, torque_n_m) -> np.ndarray:
        """The layout's columns this builder fills (others are zero): see the module docstring (memoised per
        layout: they depend on the faults, which make a new builder, not on the samples)."""
        hit = getattr(self, "_active_cols", None)
        if hit is not None and hit[0] is layout:
            return hit[1]
        cols = self._active_columns(layout)
        self._active_cols = (layout, cols)
        return cols

    def _active_columns(self, layout) -> np.ndarray:
        cols = [layout.slices["unbalance"].start + np.ravel(np.column_stack([2 * self.active, 2 * self.active + 1]))]
        if self._delta_any:
            cols += [np.arange(layout.n_inputs)[layout.slices["delta"]],
                     np.arange(layout.n_inputs)[layout.slices["ddelta"]]]
        cols += [np.array([layout.slices["torque"].start, layout.slices["accel"].start])]
        if self.coupling is not None and layout.slices["coupling"].stop > layout.slices["coupling"].start:
            cols += [np.arange(layout.n_inputs)[layout.slices["coupling"]][:3]]
        return np.concatenate(cols).astype(np.intp)

    def _coupling_loads(self, cos, sin, torque_n_m, direction, out, j) -> None:
        """The misaligned coupling's three signal columns T, T cos 2 phi, T sin 2 phi into out[:, j:j + 3] (if the
        layout has them: `j + 3` fits)."""
        if self.coupling is None or out.shape[1] < j + 3:
            return
        shaft, _, per_load = self.coupling
        c, s = cos[:, shaft], sin[:, shaft]
        t = out[:, j]
        np.multiply(np.asarray(torque_n_m) * per_load, direction, out=t)
        np.multiply(t, c * c - s * s, out=out[:, j + 1])
        np.multiply(t, 2.0 * s * c, out=out[:, j + 2])

    def build(self, speed: np.ndarray, accel: np.ndarray, phi: np.ndarray, torque_n_m, direction: np.ndarray,
              out: np.ndarray, cols: np.ndarray | None = None) -> np.ndarray:
        """u into out[n, len(cols)] (cols from `active_columns`; None: every column but mesh_force, out[n, 2 nb +
        2 nm + 2] in layout order) from input speed (rad/s), accel (rad/s^2), shaft angles phi[n, shaft] (rad),
        load torque (N m, a number or one per sample) and the input's rotation direction (+-1 per sample)."""
        nb, nm = self.nb, self.nm
        torque_n_m = np.broadcast_to(np.asarray(torque_n_m, dtype=float), speed.shape)
        n = len(speed)
        full = cols is None
        c, s = np.cos(phi), np.sin(phi)
        j = 0
        if full:
            out[:, :2 * nb] = 0.0
        if len(self.active):
            a = self.active
            cb, sb = c[:, self.active_shaft], s[:, self.active_shaft]
            ar, ai = self.active_ue.real, self.active_ue.imag
            cc = cb * ar - sb * ai
            ss = cb * ai + sb * ar
            om2 = (speed[:, None] * self.active_ratio) ** 2
            al = accel[:, None] * self.active_ratio
            if full:
                out[:, 2 * a] = om2 * cc + al * ss
                out[:, 2 * a + 1] = om2 * ss - al * cc
            else:
                na = len(a)
                out[:, 0:2 * na:2] = om2 * cc + al * ss
                out[:, 1:2 * na:2] = om2 * ss - al * cc
                j = 2 * na
        if full or self._delta_any:
            base = 2 * nb if full else j
            delta, ddot = out[:, base:base + nm], out[:, base + nm:base + 2 * nm]
            self._mesh_inputs(speed, phi, c, s, torque_n_m, delta, ddot, n)
            j = base + 2 * nm
        out[:, j] = torque_n_m * direction
        out[:, j + 1] = accel
        if full:
            out[:, j + 2:] = 0.0            # mesh_force: the contact kernel's feedback, not an input signal
        elif self.coupling is not None:
            self._coupling_loads(c, s, torque_n_m, direction, out, j + 2)
        return out

    def _mesh_inputs(self, speed, phi, c, s, torque_n_m, delta, ddot, n) -> None:
        ct, st = c.T, s.T                     # (column views; 1-D work below is on contiguous temporaries)
        for k, m in enumerate(self.meshes):
            ph = m.driving_teeth * phi[:, self.mesh_shaft[k]]
            rate = (m.driving_teeth * m.driving_speed_ratio) * speed
            d, dd = np.zeros(n), np.zeros(n)
            c1, s1 = np.cos(ph), np.sin(ph)           # cos/sin of n ph + p0 by angle addition from these
            cn, sn, order = c1, s1, 1
            for nn, amp, p0 in sorted(zip(m.te_orders, m.te_amplitudes_m, m.te_phases_rad, strict=True)):
                if nn == int(nn) and 1 <= nn <= 8:
                    while order < nn:
                        cn, sn, order = cn * c1 - sn * s1, sn * c1 + cn * s1, order + 1
                    cp, sp = amp * math.cos(p0), amp * math.sin(p0)
                    d += cp * cn - sp * sn                 # amp cos(n ph + p0)
                    dd -= nn * (sp * cn + cp * sn)         # -amp n sin(n ph + p0) (times rate below)
                else:
                    d += amp * np.cos(nn * ph + p0)
                    dd -= amp * nn * np.sin(nn * ph + p0)
            dd *= rate
            if m.stiffness_ratio_pp and np.any(torque_n_m) and k not in self.contact_meshes:
                f0 = m.force_per_load_torque_per_m * torque_n_m
                d -= (f0 / m.stiffness_n_per_m * 0.5 * m.stiffness_ratio_pp) * c1
            for shaft, g in self.ecc[k]:
                cp, sp = math.cos(g.phase_rad), math.sin(g.phase_rad)
                ce = ct[shaft] * cp - st[shaft] * sp
                se = st[shaft] * cp + ct[shaft] * sp
                d -= g.eccentricity_m * (g.a_x * ce + g.a_y * se)
                dd -= (g.eccentricity_m * g.speed_ratio) * speed * (g.a_y * ce - g.a_x * se)
            delta[:, k] = d
            ddot[:, k] = dd
        for k, shaft, offset, width, amp, load in self.defects:
            x = np.mod(phi[:, shaft] + offset + math.pi, 2 * math.pi) - math.pi
            win = np.where(np.abs(x) < 0.5 * width, 0.5 * (1.0 + np.cos(2 * math.pi * x / width)), 0.0)
            delta[:, k] += (amp + load * np.abs(torque_n_m)) * win
