"""The rotating transfer path from each ring-planet mesh to a sensor on a fixed ring (planet-pass modulation).

In the structural model every ring-planet mesh reaches the ring's seat the same way wherever its planet is (the ring
is a rigid body on its support), so a fixed sensor would see no modulation by the planets' passing. On a real ring
each mesh's vibration reaches a sensor through the ring's own wall, strongly when the planet is near the sensor and
weakly when it is far (McFadden & Smith 1985, Proc. IMechE C 199, 65-70: the amplitude of each planet's vibration
varies with its distance from the transducer as a window; Inalpolat & Kahraman 2009, J. Sound Vib. 323, 677-696:
one amplitude-modulation function per planet, periodic in the carrier angle, shifted by the planet's position).
Following them, a ring sensor at angle phi_s gets, in its radial direction e_r(phi_s), on top of its structural
signal (the housing point's or the ring body's acceleration):
  a_s(t) = sum_n w(phi_n(t) - phi_s) (F_rn(t) - F_rn,static) / m_local,
phi_n(t) = psi_n + carrier angle (planet n's position in the rig axes), F_rn the ring-planet mesh force of planet n
(the contact law's, or the linear mesh's), F_rn,static its static part under the current load torque (the
quasi-static deflection of the ring under a passing planet has a negligible acceleration), m_local the local mass of
the path (default: the mass of the ring's arc under the window, m_ring W / 2 pi: an assumption, of the order of how
the ring's wall near the mesh answers the force) and w a
window of full width W in the angular distance d (wrapped to [-pi, pi)):
  hann         w = (1 + cos(2 pi d / W)) / 2 for |d| < W / 2, else 0 (McFadden & Smith's shape; W = 360 deg:
               maximal over the sensor, zero opposite it);
  rectangular  w = 1 for |d| < W / 2 (a planet seen only while near);
  tukey        flat over the middle half of W, half-cosine tapers over the outer quarters (Tukey, alpha = 0.5).
The sensor's x, y, z channels take e_r . e_x, e_r . e_y, 0 of a_s. The carrier angle comes from the carrier's shaft
(the engine's shaft angles); a star stage (carrier fixed) has no planet passes, so w is constant.

A sensor on the ring body itself (no housing point): the model takes the stage's geometry frozen at carrier angle 0
(docs/planetary.md, "Frames"), so the ring's lateral response to its planets is its response in the carrier frame
(exact for an isotropic ring support, as the standalone model shows); in the rig's axes it is turned by the carrier
angle, a_xy = R(theta_c) a_xy,frozen (the Coriolis and centripetal parts, 2 w_c v and w_c^2 u, are O(w_c / w) of the
acceleration at a frequency w, and dropped). Without this the net force of sequentially phased planets, which rotates
with the carrier, would shake the ring at l f_m instead of l f_m -+ f_c. A sensor at a housing point sees the housing's
fixed-frame motion as the model gives it (the frozen approximation of the casing's response to the stage's net
force; see docs/planetary.md).

Sidebands (docs/planetary.md, "Sidebands"): with w expanded as sum_k W_k e^{i k d} and each planet's mesh force
periodic in its own mesh phase, the fixed sensor sees lines at l f_m + k f_c only where sum_n e^{i (k psi_n - 2 pi l
gamma_n)} != 0 (gamma_n the planets' mesh phases): for in-phase planets k a multiple of N, for sequentially phased
ones k = -l Z_r (mod N) (with the ring fixed); Inalpolat & Kahraman's classification, and McFadden & Smith's
explanation of the asymmetry.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

WINDOWS = ("hann", "rectangular", "tukey")


def ring_sensor(model, location: str):
    """(StageModel, RingSensor) of a ring sensor named `location`, None if none has that name."""
    for stage in getattr(model, "planetary", ()):
        for sensor in stage.config.ring_sensors:
            if sensor.name == location:
                return stage, sensor
    return None


def window(d: np.ndarray, kind: str, width_rad: float) -> np.ndarray:
    """w(d) of the angular distances d (rad, any range) for a window of full width width_rad (module docstring)."""
    d = np.mod(np.asarray(d, dtype=float) + math.pi, 2.0 * math.pi) - math.pi
    x = np.abs(d) / (0.5 * width_rad)          # 0 at the sensor, 1 at the window's edge
    inside = x < 1.0
    if kind == "hann":
        return np.where(inside, 0.5 * (1.0 + np.cos(math.pi * x)), 0.0)
    if kind == "rectangular":
        return inside.astype(float)
    if kind == "tukey":
        taper = 0.5 * (1.0 + np.cos(math.pi * (2.0 * x - 1.0)))
        return np.where(x <= 0.5, 1.0, np.where(inside, taper, 0.0))
    raise ValueError(f"window must be one of {WINDOWS}, got {kind!r}")


@dataclass
class _Path:
    """One ring sensor channel: output row, gain e_r . e_d / m_local, sensor angle, its stage's ring meshes' force rows,
    their static force per unit load (torque x direction), the planets' angles, the carrier's shaft (None: fixed)."""

    row: int
    gain: float
    angle: float
    force_rows: np.ndarray
    static_per_load: np.ndarray
    planet_angles: np.ndarray
    carrier_shaft: int | None
    carrier_ratio: float
    window: str
    width: float
    rotate: tuple[int, int] | None = None     # the (x, y) rows of a ring-body sensor to turn by the carrier angle


class RingTransferPath:
    """Adds the windowed ring-planet mesh forces to the physical signals of the ring sensors' output rows."""

    def __init__(self, model, sensor_specs, first_sensor_row: int, mesh_force_row, static_per_load, shaft_names):
        """sensor_specs: the SensorSpec of each sensor row (rows first_sensor_row ...); mesh_force_row(k): the output
        row of engine mesh k's force; static_per_load[k]: its static force per unit torque x direction."""
        self.paths: list[_Path] = []
        self.rotations: list[tuple[int, int, int]] = []     # (x row, y row, carrier shaft) of ring-body sensors
        first, ring_meshes = len(model.train.meshes), {}
        for stage in model.planetary:       # engine mesh indices: the parallel meshes, then each stage's in turn
            ring_meshes[stage.name] = [first + j for j, m in enumerate(stage.meshes) if m.kind == "ring"]
            first += len(stage.meshes)
        for j, spec in enumerate(sensor_specs):
            found = ring_sensor(model, spec.location) if spec.kind == "accelerometer" else None
            if found is None:
                continue
            stage, sensor = found
            position = sum(1 for s in sensor_specs[:j] if s is spec)
            direction = spec.directions[position]
            on_ring = sensor.housing_point is None or model.housing is None
            if position == 0 and on_ring and not stage.config.carrier.fixed:
                if "x" not in spec.directions or "y" not in spec.directions:
                    from gear_rig.errors import ConfigError
                    raise ConfigError(f"sensor {spec.name!r}: a sensor on the ring body measures x and y (its "
                                      "frozen-geometry motion is turned by the carrier angle), got directions "
                                      f"{spec.directions!r}")
                self.rotations.append((first_sensor_row + j + spec.directions.index("x"),
                                       first_sensor_row + j + spec.directions.index("y"),
                                       shaft_names.index(stage.config.carrier.shaft)))
            radial = {"x": math.cos(sensor.angle_rad), "y": math.sin(sensor.angle_rad), "z": 0.0}[direction]
            if radial == 0.0:
                continue
            cfg = stage.config
            tp = cfg.transfer_path
            mass = tp.local_mass_kg if tp.local_mass_kg is not None else cfg.ring.mass_kg * tp.width_rad / (2 * math.pi)
            ring = ring_meshes[stage.name]
            carrier = cfg.carrier
            self.paths.append(_Path(
                first_sensor_row + j, radial * spec.sensitivity / mass, sensor.angle_rad,
                np.array([mesh_force_row(k) for k in ring], dtype=np.intp),
                np.array([static_per_load[k] for k in ring]), np.asarray(cfg.planets.angles_rad, dtype=float),
                None if carrier.fixed else shaft_names.index(carrier.shaft),
                stage.train.speed_ratio["carrier"], tp.window, tp.width_rad))

    def __bool__(self) -> bool:
        return bool(self.paths or self.rotations)

    def apply(self, Y: np.ndarray, phi: np.ndarray, load: np.ndarray) -> None:
        """Y[n, rows] += the windowed terms, for shaft angles phi[n, shafts] (rad) and load = torque x direction[n]
        (N m). The mesh-force rows of Y must hold the chunk's tooth forces already."""
        for rx, ry, shaft in self.rotations:
            c, s = np.cos(phi[:, shaft]), np.sin(phi[:, shaft])
            x, y = Y[:, rx].copy(), Y[:, ry].copy()
            Y[:, rx] = c * x - s * y
            Y[:, ry] = s * x + c * y
        for p in self.paths:
            carrier = phi[:, p.carrier_shaft] if p.carrier_shaft is not None else np.zeros(len(Y))
            w = window(p.planet_angles[None, :] + carrier[:, None] - p.angle, p.window, p.width)
            dyn = Y[:, p.force_rows] - load[:, None] * p.static_per_load[None, :]
            Y[:, p.row] += p.gain * np.einsum("ij,ij->i", w, dyn)
