"""The gear train as a graph: shaft speeds and directions, shaft positions, and each mesh's
driving gear and line-of-action parameters (the seed's eqs. 2-4).

Power flows from the input shaft outwards, so in each mesh the gear nearer the input (in meshes)
drives. Shaft speeds follow from tooth counts: an external mesh reverses the direction. A planetary stage
(`gear_rig.model.planetary`) links the shafts of its two turning members (coaxial: one position) with the ratio of
Willis' equation for its fixed member; the member nearer the input is the stage's input.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from gear_rig.errors import ConfigError
from gear_rig.model.config import RigConfig
from gear_rig.model.planetary.kinematics import StageTrain, stage_link, stage_train

_POSITION_TOL_M = 1e-6
_RATIO_TOL = 1e-9


@dataclass(frozen=True)
class ResolvedMesh:
    """One mesh with its driving gear i and driven gear j resolved (seed's notation).

    helix_rad is the seed's beta_ij (> 0 when gear i is left-handed; the reference helix angle), azimuth_rad its
    alpha_ij (centre line from gear i to gear j, counter-clockwise from x), sign its sgn (+1 when gear i turns
    counter-clockwise), psi_rad its psi_ij (eq. 3). Radii are transverse base radii. `element` is the mesh
    element, 'consistent' or 'paper' (`gear_rig.model.elements.mesh`).
    """

    name: str
    index: int
    driving_gear: str
    driven_gear: str
    helix_rad: float
    azimuth_rad: float
    sign: int
    transverse_pressure_angle_rad: float
    base_radius_driving_m: float
    base_radius_driven_m: float
    stiffness_n_per_m: float
    damping_n_s_per_m: float
    driving_teeth: int
    element: str = "consistent"

    @property
    def base_helix_rad(self) -> float:
        """The signed base helix angle beta_b, tan(beta_b) = tan(beta) cos(alpha_t): the inclination of the flank
        normal of an involute helicoid to the transverse plane (the line of action of the tooth force)."""
        return math.atan(math.tan(self.helix_rad) * math.cos(self.transverse_pressure_angle_rad))

    @property
    def line_of_action_helix_rad(self) -> float:
        """The helix angle the element's line of action is inclined at: beta_b for the `consistent` element (the
        flank normal), the seed's reference beta for `paper` (its eq. 17 as printed)."""
        return self.helix_rad if self.element == "paper" else self.base_helix_rad

    @property
    def psi_rad(self) -> float:
        if self.sign > 0:
            return -self.transverse_pressure_angle_rad + self.azimuth_rad
        return self.transverse_pressure_angle_rad + self.azimuth_rad - math.pi


@dataclass(frozen=True)
class GearTrain:
    """speed_ratio[shaft] = shaft speed / input-shaft speed (signed); positions of shaft axes in m."""

    input_shaft: str
    speed_ratio: dict
    position_m: dict
    meshes: tuple[ResolvedMesh, ...]
    stages: tuple[StageTrain, ...] = ()

    def mesh_frequency_hz(self, mesh: ResolvedMesh, input_speed_rad_s: float, shaft_of: dict) -> float:
        ratio = self.speed_ratio[shaft_of[mesh.driving_gear]]
        return mesh.driving_teeth * abs(ratio * input_speed_rad_s) / (2.0 * math.pi)


def _check_pair(cfg: RigConfig, k: int) -> None:
    mesh = cfg.meshes[k]
    a, b = cfg.gear(mesh.gear_a), cfg.gear(mesh.gear_b)
    path = f"meshes[{k}]"
    if a.shaft == b.shaft:
        raise ConfigError(f"{path}: gears {a.name!r} and {b.name!r} are both on shaft {a.shaft!r}; "
                          "a mesh must join two shafts")
    if not math.isclose(a.helix_angle_rad, b.helix_angle_rad, rel_tol=1e-9, abs_tol=1e-12):
        raise ConfigError(f"{path}: gears {a.name!r} and {b.name!r} have different helix angles "
                          f"({math.degrees(a.helix_angle_rad):g} and {math.degrees(b.helix_angle_rad):g} deg)")
    if a.helix_angle_rad > 0 and a.hand == b.hand:
        raise ConfigError(f"{path}: external helical gears {a.name!r} and {b.name!r} must have opposite "
                          f"hands, both are {a.hand!r}")
    if not math.isclose(a.normal_module_m, b.normal_module_m, rel_tol=1e-9):
        raise ConfigError(f"{path}: gears {a.name!r} and {b.name!r} have different normal modules "
                          f"({a.normal_module_m:g} and {b.normal_module_m:g} m)")
    if not math.isclose(a.normal_pressure_angle_rad, b.normal_pressure_angle_rad, rel_tol=1e-9):
        raise ConfigError(f"{path}: gears {a.name!r} and {b.name!r} have different pressure angles")


def resolve_gear_train(cfg: RigConfig) -> GearTrain:
    """Walk the mesh graph from the input shaft; raise ConfigError if the train cannot turn."""
    for k in range(len(cfg.meshes)):
        _check_pair(cfg, k)
    shaft_of = {g.name: g.shaft for g in cfg.gears}
    ratio = {cfg.drive.shaft: 1.0}
    position = {cfg.drive.shaft: (0.0, 0.0)}
    depth = {cfg.drive.shaft: 0}
    queue = deque([cfg.drive.shaft])
    seen_meshes: set[int] = set()
    seen_stages: dict[int, str] = {}   # stage index -> the role of its member nearer the input
    while queue:
        shaft = queue.popleft()
        for i, stage in enumerate(cfg.planetary_stages):
            ra, a, rb, b, r_ba = stage_link(stage)
            if i in seen_stages or shaft not in (a, b):
                continue
            here_role, other, factor = (ra, b, r_ba) if shaft == a else (rb, a, 1.0 / r_ba)
            seen_stages[i] = here_role
            new_ratio = ratio[shaft] * factor
            if other in ratio:
                if not math.isclose(ratio[other], new_ratio, rel_tol=_RATIO_TOL):
                    raise ConfigError(
                        f"planetary_stages[{i}] ({stage.name!r}) closes a loop whose speed ratios disagree: shaft "
                        f"{other!r} would turn at {ratio[other]:.6g} and at {new_ratio:.6g} times the input speed")
                if math.dist(position[other], position[shaft]) > _POSITION_TOL_M:
                    raise ConfigError(
                        f"planetary_stages[{i}] ({stage.name!r}) joins shafts {shaft!r} and {other!r}, which the "
                        f"meshes place apart ({position[shaft]} and {position[other]} m); a stage's shafts are coaxial")
                continue
            ratio[other], position[other], depth[other] = new_ratio, position[shaft], depth[shaft] + 1
            queue.append(other)
        for k, mesh in enumerate(cfg.meshes):
            if k in seen_meshes or shaft not in (shaft_of[mesh.gear_a], shaft_of[mesh.gear_b]):
                continue
            seen_meshes.add(k)
            here, there = (mesh.gear_a, mesh.gear_b) if shaft_of[mesh.gear_a] == shaft else (mesh.gear_b, mesh.gear_a)
            g_here, g_there = cfg.gear(here), cfg.gear(there)
            other = g_there.shaft
            new_ratio = -ratio[shaft] * g_here.teeth / g_there.teeth
            sign = 1.0 if here == mesh.gear_a else -1.0
            dist = g_here.pitch_radius_m + g_there.pitch_radius_m
            x0, y0 = position[shaft]
            new_pos = (x0 + sign * dist * math.cos(mesh.azimuth_rad), y0 + sign * dist * math.sin(mesh.azimuth_rad))
            if other in ratio:
                if not math.isclose(ratio[other], new_ratio, rel_tol=_RATIO_TOL):
                    raise ConfigError(
                        f"meshes[{k}] ({mesh.name!r}) closes a loop whose speed ratios disagree: shaft {other!r} "
                        f"would turn at {ratio[other]:.6g} and at {new_ratio:.6g} times the input speed")
                if math.dist(position[other], new_pos) > _POSITION_TOL_M:
                    raise ConfigError(
                        f"meshes[{k}] ({mesh.name!r}) closes a loop whose centre distances and azimuths "
                        f"disagree: shaft {other!r} would sit at {position[other]} and at {new_pos} m")
                continue
            ratio[other], position[other], depth[other] = new_ratio, new_pos, depth[shaft] + 1
            queue.append(other)
    for shaft in cfg.shafts:
        if shaft.name not in ratio:
            raise ConfigError(f"shaft {shaft.name!r} is not connected to the input shaft "
                              f"{cfg.drive.shaft!r} by any mesh, so its speed is undefined")
    resolved = tuple(_resolve_mesh(cfg, k, shaft_of, ratio, depth) for k in range(len(cfg.meshes)))
    stages = []
    for i, stage in enumerate(cfg.planetary_stages):
        role = seen_stages[i]
        stages.append(stage_train(stage, i, role, ratio[stage.member(role).shaft]))
    return GearTrain(cfg.drive.shaft, ratio, position, resolved, tuple(stages))


def _resolve_mesh(cfg: RigConfig, k: int, shaft_of: dict, ratio: dict, depth: dict) -> ResolvedMesh:
    mesh = cfg.meshes[k]
    a, b = cfg.gear(mesh.gear_a), cfg.gear(mesh.gear_b)
    if depth[b.shaft] < depth[a.shaft]:
        gi, gj, azimuth = b, a, mesh.azimuth_rad + math.pi
    else:
        gi, gj, azimuth = a, b, mesh.azimuth_rad
    helix = gi.helix_angle_rad if gi.hand == "left" else -gi.helix_angle_rad
    if cfg.drive.mesh_sign_convention == "paper":
        sign = cfg.drive.direction
    else:
        sign = int(math.copysign(1, ratio[gi.shaft] * cfg.drive.direction))
    return ResolvedMesh(
        name=mesh.name, index=k, driving_gear=gi.name, driven_gear=gj.name, helix_rad=helix,
        azimuth_rad=azimuth % (2.0 * math.pi), sign=sign,
        transverse_pressure_angle_rad=gi.transverse_pressure_angle_rad,
        base_radius_driving_m=gi.base_radius_m, base_radius_driven_m=gj.base_radius_m,
        stiffness_n_per_m=mesh.stiffness_n_per_m, damping_n_s_per_m=mesh.damping_n_s_per_m,
        driving_teeth=gi.teeth, element=mesh.element)


@dataclass(frozen=True)
class ToothPairing:
    """How the teeth of a mesh's two gears meet: z_a, z_b teeth, their greatest common factor, the hunting period
    (tooth pairs, lcm(z_a, z_b), after which the same teeth meet again), the revolutions of each gear in that period,
    and whether the pair is a hunting-tooth pair (common factor 1: every tooth meets every tooth)."""

    mesh: str
    teeth_a: int
    teeth_b: int
    common_factor: int
    hunting_period_pairs: int
    revolutions_a: int
    revolutions_b: int

    @property
    def hunting(self) -> bool:
        return self.common_factor == 1


def tooth_pairing(config: RigConfig) -> tuple[ToothPairing, ...]:
    """Every mesh's ToothPairing: with a common factor g > 1 a gear's tooth meets only every g-th tooth of its mate, and
    the whole mesh repeats after z_b / g revolutions of gear a, so a fault on one gear shows in the other's
    synchronous average too (docs/variability.md, "Hunting-tooth gear sets")."""
    out = []
    for m in config.meshes:
        za, zb = config.gear(m.gear_a).teeth, config.gear(m.gear_b).teeth
        g = math.gcd(za, zb)
        period = za * zb // g
        out.append(ToothPairing(m.name, za, zb, g, period, period // za, period // zb))
    return tuple(out)


def tooth_mesh_angles_rad(config: RigConfig, train: GearTrain, gear: str, tooth: int) -> dict[str, float]:
    """For each mesh `gear` is in: the angle of its shaft (rad, in [0, 2 pi); the shaft's own signed angle, counter-
    clockwise seen from +z, 0 at a run's first sample) at which tooth `tooth` stands at that mesh's pitch point.

    The numbering (docs/variability.md, "Tooth numbering"): teeth are counted 0 .. z - 1 counter-clockwise in the
    gear's own frame, tooth 0 on the gear's angle-0 line, so tooth k sits at phi + 2 pi k / z for a shaft angle phi;
    it meshes when that direction points at the mate's centre (the mesh's centre line from this gear, `azimuth_rad`
    from the driving gear, plus pi from the driven one). So a gear turning counter-clockwise meshes its teeth in
    falling order (k, k - 1, ...), one turning clockwise in rising order."""
    g = config.gear(gear)
    if isinstance(tooth, bool) or not isinstance(tooth, int) or not 0 <= tooth < g.teeth:
        raise ValueError(f"tooth must be an integer in [0, {g.teeth}), got {tooth!r}")
    out = {}
    for m in train.meshes:
        if gear not in (m.driving_gear, m.driven_gear):
            continue
        towards_mate = m.azimuth_rad + (0.0 if gear == m.driving_gear else math.pi)
        out[m.name] = (towards_mate - 2.0 * math.pi * tooth / g.teeth) % (2.0 * math.pi)
    return out
