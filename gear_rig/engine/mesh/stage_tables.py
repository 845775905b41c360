"""The contact meshes of planetary stages: one `MeshTables` per sun-planet and ring-planet mesh, as for a parallel mesh
(gear_rig/engine/mesh/tables.py), built from the stage's tooth geometry, the instance's tooth errors and the faults.

Indexing: the engine's meshes are the parallel meshes (model.train.meshes, 0 .. n_p - 1) followed by every stage's 2N
meshes in `StageModel.meshes` order (sun-planet 1..N, then ring-planet 1..N), stage after stage: `stage_meshes`.
A stage mesh's `vector` is its feedback's input and output direction; its mean stiffness and damping are in the
model's K and C, so the kernel adds only the fluctuation, the errors, the damage and the separation, as for a
parallel mesh.

Per stage mesh (docs/planetary.md, "The time domain"):
- pair tables: the sun-planet pair is the parallel meshes' external pair (`gear_rig.model.gears.stiffness`) with the
  kinematic driver as gear 1 (`MeshPhase.planet_drives`); the ring-planet pair is the internal pair of
  `gear_rig.model.planetary.internal_mesh` (planet external, ring internal). Tables are scaled to the stage's mean
  mesh stiffness (its `stiffness_n_per_m`, geometry or given), as parallel meshes are.
- tooth indices of pair n (`StageModel.pair_teeth`): gear 1 of the tables is the mate (sun or ring), gear 2 the
  planet, over the hunting period lcm(Z_mate, Z_p).
- tooth errors (ISO 1328-1 class of the stage, instance seed): one draw for the sun, one for the ring and, for each
  planet, one per flank (its sun-side and ring-side flanks are cut and loaded independently); a gear's draw comes from
  SeedSequence([instance seed, SEED_TAG, stage index, body]) with body 0 the sun, 1 the ring, 2 + 2n / 3 + 2n planet
  n's sun / ring flank, so a planetary rig's parallel gears keep their own draws.
- damage: `ToothDefect`s on `<stage>.sun`, `.ring`, `.planet<n>` (gear_rig/engine/faults/planetary.py; a planet's on
  the flank(s) named);
- planet position error: planet n's pin off by Delta (tangential, radial) shifts both of its meshes by -n_p . Delta
  (n_p the planet's translation entries of the mesh vector), added to every separation of those meshes.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from gear_rig.engine.mesh.table_types import MeshTables
from gear_rig.engine.mesh.tables import POINTS_PER_PITCH, recommended_backlash_m

SEED_TAG = 0x57A6E
FORM_BASIS = 4


@dataclasses.dataclass(frozen=True)
class StageMeshRef:
    """One stage mesh in the engine's mesh order: global index, the stage (`StageModel`), its index in
    stage.meshes."""

    index: int
    stage: object
    local: int

    @property
    def mesh(self):
        return self.stage.meshes[self.local]


def stage_meshes(model) -> list[StageMeshRef]:
    out, k = [], len(model.train.meshes)
    for stage in model.planetary:
        for j in range(len(stage.meshes)):
            out.append(StageMeshRef(k, stage, j))
            k += 1
    return out


def stage_mesh(model, k: int) -> StageMeshRef:
    """The stage mesh of engine mesh index k (>= the number of parallel meshes)."""
    return stage_meshes(model)[k - len(model.train.meshes)]


def mesh_vector(model, k: int) -> np.ndarray:
    """The mesh vector of engine mesh k (parallel or stage)."""
    if k < len(model.train.meshes):
        return np.asarray(model.mesh_vectors[k])
    return stage_mesh(model, k).mesh.vector


def _pairs(stage, kind: str, planet_drives: bool):
    """(the external pair with the kinematic driver as gear 1, the internal pair, the planets' bore radius)."""
    from gear_rig.model.planetary.geometry import stage_pairs
    cfg = stage.config
    external, internal = stage_pairs(cfg)
    bore = None if cfg.planets.bore_diameter_m is None else cfg.planets.bore_diameter_m / 2.0
    if kind == "sun" and planet_drives:
        external = dataclasses.replace(external, teeth_1=external.teeth_2, teeth_2=external.teeth_1)
    return external, internal, bore


def _tables_fn(stage, kind: str, planet_drives: bool, material):
    """f(s, mate Tooth, planet Tooth) -> (k transverse, e transverse) of one tooth pair of this mesh kind."""
    from gear_rig.model.gears.stiffness import pair_tables
    from gear_rig.model.planetary.internal_mesh import internal_pair_tables
    external, internal, bore = _pairs(stage, kind, planet_drives)
    if kind == "ring":
        return (lambda s, mate, planet: internal_pair_tables(internal, s, planet, mate, planet_drives,
                                                             material=material, planet_bore_radius_m=bore)), internal
    if planet_drives:       # gear 1 the planet
        return (lambda s, mate, planet: pair_tables(external, s, planet, mate, material=material,
                                                    bore_radius_1_m=bore)), external
    return (lambda s, mate, planet: pair_tables(external, s, mate, planet, material=material,
                                                bore_radius_2_m=bore)), external


def _material(stage):
    """The stage's tooth material (its rig-file material; steel when built in code without one)."""
    from gear_rig.model.gears.tooth_compliance import STEEL, Material
    mat = stage.config.material
    if mat is None:
        return STEEL
    return Material(mat.youngs_modulus_pa, mat.youngs_modulus_pa / (2.0 * mat.shear_modulus_pa) - 1.0)


def _gear_errors(stage, body: int, teeth: int, pitch_radius_m: float, instance_seed: int):
    from gear_rig.model.gears.errors import draw_gear_errors
    cfg = stage.config
    if cfg.accuracy_grade is None:
        return None
    rng = np.random.default_rng(np.random.SeedSequence([int(instance_seed), SEED_TAG, stage.index, body]))
    return draw_gear_errors(teeth, pitch_radius_m, cfg.normal_module_m, cfg.face_width_m, cfg.accuracy_grade, rng,
                            transverse_pressure_angle_rad=cfg.transverse_pressure_angle_rad)


def _basis(fn, s: np.ndarray, fe: float, slot: int) -> np.ndarray:
    """Separation tables [7, G] of unit deviations (pitch, profile slope, helix slope, form P2..P5) on the mate's
    (slot 1) or the planet's (slot 2) tooth: the separation is linear in the deviation."""
    from gear_rig.model.gears.errors import FlankDeviation
    from gear_rig.model.gears.stiffness import Tooth
    basis = [FlankDeviation(offset_m=1.0), FlankDeviation(profile_slope_m=1.0), FlankDeviation(helix_slope_m=1.0)]
    basis += [FlankDeviation(profile_form_m=tuple(float(i == j) for i in range(FORM_BASIS))) for j in range(FORM_BASIS)]
    rows = []
    for dev in basis:
        tooth = Tooth(deviation=dev)
        rows.append(fe * (fn(s, tooth, None) if slot == 1 else fn(s, None, tooth))[1])
    out = np.array(rows)
    out.flags.writeable = False
    return out


def _error_rows(errors, teeth: int, basis: np.ndarray) -> np.ndarray:
    out = np.zeros((teeth, basis.shape[1]))
    if errors is None:
        return out
    for t in range(teeth):
        dev = errors.deviation(t)
        coef = np.r_[dev.offset_m, dev.profile_slope_m, dev.helix_slope_m,
                     np.resize(np.asarray(dev.profile_form_m, dtype=float), FORM_BASIS)]
        out[t] = coef @ basis
    return out


def _damaged_tooth(defect, path_m: float, pitch_fraction: float):
    """The stiffness module's Tooth of a resolved ToothDefect (the parallel meshes' rules: a chip from the tip, a spall
    about the pitch point), path_m the pair's path of contact, pitch_fraction the pitch point on the tooth's own
    profile (0 root, 1 tip)."""
    from gear_rig.model.gears.stiffness import ContactLoss, RootCrack, Tooth
    if defect.kind == "crack":
        return Tooth(crack=RootCrack(defect.depth_fraction, width_fraction=defect.width_fraction))
    lost = min(1.0, defect.size_mm * 1e-3 / path_m)
    w = defect.width_fraction
    if defect.kind == "chip":
        return Tooth(contact_loss=(ContactLoss(0.0, w, max(0.0, 1.0 - lost), 1.0),))
    lo, hi = max(0.0, pitch_fraction - 0.5 * lost), min(1.0, pitch_fraction + 0.5 * lost)
    return Tooth(contact_loss=(ContactLoss(0.5 - 0.5 * w, 0.5 + 0.5 * w, lo, max(hi, lo + 1e-9)),))


def _defects_on(faults, stage, kind: str, planet: int):
    """(mate tooth defects, planet tooth defects) of one mesh."""
    if faults is None:
        return [], []
    name = stage.config.name
    mate = [d for d in faults.tooth_defects if d.gear == f"{name}.{kind}"]
    planet_defects = [d for d in faults.tooth_defects if d.gear == f"{name}.planet{planet + 1}"
                      and (d.flank or "both") in (kind, "both")]
    return mate, planet_defects


def _pitch_fractions(pair, kind: str, planet_drives: bool, s_pitch: float) -> tuple[float, float]:
    """The pitch point on the mate's and the planet's active profile (0 root, 1 tip)."""
    eps = pair.transverse_contact_ratio
    if kind == "ring":
        u = s_pitch if planet_drives else eps - s_pitch
        return 1.0 - u / eps, u / eps
    # external pair, gear 1 the driver: gear 1's fraction s / eps, gear 2's 1 - s / eps
    driver, driven = s_pitch / eps, 1.0 - s_pitch / eps
    return (driven, driver) if planet_drives else (driver, driven)


def _teeth_maps(stage, local: int, period: int) -> tuple[np.ndarray, np.ndarray]:
    pairs = np.array([stage.pair_teeth(local, n) for n in range(period)], dtype=np.int64)
    t1, t2 = np.ascontiguousarray(pairs[:, 0]), np.ascontiguousarray(pairs[:, 1])
    t1.flags.writeable = t2.flags.writeable = False
    return t1, t2


def _position_offset(faults, stage, mesh) -> float:
    """-n_p . Delta of this mesh's planet (module docstring), m along the mesh deflection."""
    if faults is None:
        return 0.0
    for e in getattr(faults, "planet_position_errors", ()):
        if e.stage == stage.config.name and e.planet - 1 == mesh.planet:
            psi = stage.planet_angles_rad[mesh.planet]
            radial = np.array([math.cos(psi), math.sin(psi), 0.0])
            tangential = np.array([-math.sin(psi), math.cos(psi), 0.0])
            delta = 1e-6 * (e.tangential_um * tangential + e.radial_um * radial)
            return -float(mesh.vector[stage.planet_dofs[mesh.planet][:3]] @ delta)
    return 0.0


def stage_tables(model, ref: StageMeshRef, settings, faults, cache: dict, instance_cache: dict) -> MeshTables:
    """The MeshTables of one stage mesh (module docstring)."""
    from gear_rig.model.gears.stiffness import Tooth
    stage, mesh = ref.stage, ref.mesh
    cfg = stage.config
    spec = cfg.sun_planet if mesh.kind == "sun" else cfg.ring_planet
    ph = mesh.phase
    mate_teeth = cfg.member(mesh.kind).teeth
    period = math.lcm(mate_teeth, cfg.planets.teeth)
    backlash = spec.backlash_m if spec.backlash_m is not None else recommended_backlash_m(cfg.carrier_radius_m,
                                                                                            cfg.normal_module_m)
    backlash = backlash if settings.contact_loss else math.inf
    offset = _position_offset(faults, stage, mesh)
    if spec.tooth_stiffness == "constant" or not settings.mesh_fluctuation:
        if offset:
            raise ValueError("a planet position error needs the meshes' tooth-pair tables (tooth_stiffness "
                             "potential_energy and mesh_fluctuation on)")
        return MeshTables(ref.index, 0, mesh.stiffness_n_per_m, mesh.damping_n_s_per_m, backlash,
                          settings.contact_loss, phase_rate=ph.rate_per_rad, phase_offset=0.0, period=1)
    material = _material(stage)
    fn, pair = _tables_fn(stage, mesh.kind, ph.planet_drives, material)
    c = math.cos(cfg.helix_angle_rad)
    fk, fe = 1.0 / (c * c), c
    Q = POINTS_PER_PITCH
    eps = pair.transverse_contact_ratio + pair.overlap_ratio
    G = int(math.ceil(eps * Q)) + 2
    s = np.arange(G) / Q
    key = ("stage", stage.index, mesh.kind)
    if key not in cache:
        k_ideal = fk * fn(s, None, None)[0]
        k_ideal[s >= eps] = 0.0
        k_ideal.flags.writeable = False
        cache[key] = {"ideal": k_ideal, "basis1": _basis(fn, s, fe, 1), "basis2": _basis(fn, s, fe, 2)}
    shared = cache[key]
    mkey = ("stage_maps", stage.index, ref.local)
    if mkey not in cache:
        cache[mkey] = _teeth_maps(stage, ref.local, period)
    t1map, t2map = cache[mkey]
    k_ideal = shared["ideal"]
    scale = mesh.stiffness_n_per_m / float(0.5 * (k_ideal[:-1] + k_ideal[1:]).sum() / Q)

    mate_defects, planet_defects = _defects_on(faults, stage, mesh.kind, mesh.planet)
    f_mate, f_planet = _pitch_fractions(pair, mesh.kind, ph.planet_drives, ph.pitch_point_path)
    path = pair.length_of_path_of_contact_m
    v1 = np.zeros(mate_teeth, dtype=np.int64)
    v2 = np.zeros(cfg.planets.teeth, dtype=np.int64)
    teeth1, teeth2 = [None], [None]
    for d in mate_defects:
        teeth1.append(_damaged_tooth(d, path, f_mate))
        v1[d.tooth] = len(teeth1) - 1
    for d in planet_defects:
        teeth2.append(_damaged_tooth(d, path, f_planet))
        v2[d.tooth] = len(teeth2) - 1
    tables = []
    for a in teeth1:
        for b in teeth2:
            if a is None and b is None:
                tables.append(k_ideal * scale)
            else:
                kt = fk * fn(s, a or Tooth(), b or Tooth())[0]
                kt[s >= eps] = 0.0
                tables.append(kt * scale)

    ekey = ("stage_errors", stage.index, ref.local, settings.tooth_errors, settings.instance_seed)
    if ekey not in instance_cache:
        e1 = np.zeros((mate_teeth, G))
        e2 = np.zeros((cfg.planets.teeth, G))
        if settings.tooth_errors:
            mate_body = 0 if mesh.kind == "sun" else 1
            planet_body = 2 + 2 * mesh.planet + (0 if mesh.kind == "sun" else 1)
            r_mate = cfg.pitch_radius_m(mate_teeth)
            e1 = _error_rows(_gear_errors(stage, mate_body, mate_teeth, r_mate, settings.instance_seed), mate_teeth,
                             shared["basis1"])
            e2 = _error_rows(_gear_errors(stage, planet_body, cfg.planets.teeth, cfg.pitch_radius_m(cfg.planets.teeth),
                                          settings.instance_seed), cfg.planets.teeth, shared["basis2"])
        e1.flags.writeable = e2.flags.writeable = False
        instance_cache[ekey] = (e1, e2)
    e1, e2 = instance_cache[ekey]
    if offset:
        e1 = e1 + np.where(s < eps, offset, 0.0)[None, :]
    return MeshTables(ref.index, 1, mesh.stiffness_n_per_m, mesh.damping_n_s_per_m, backlash, settings.contact_loss,
                      phase_rate=ph.rate_per_rad, phase_offset=ph.offset % period, period=period, epsilon_gamma=eps,
                      points_per_pitch=Q, k_tables=np.array(tables), v1=v1, v2=v2, e1=e1, e2=e2, t1map=t1map,
                      t2map=t2map)


def build_stage_tables(model, settings, faults=None, cache: dict | None = None,
                       instance_cache: dict | None = None) -> list[MeshTables]:
    """One MeshTables per stage mesh whose `mesh_model` is contact (none with settings.mesh_physics 'linear'), in the
    engine's mesh order."""
    if settings.mesh_physics == "linear" or not model.planetary:
        return []
    cache = {} if cache is None else cache
    instance_cache = {} if instance_cache is None else instance_cache
    out = []
    for ref in stage_meshes(model):
        cfg = ref.stage.config
        spec = cfg.sun_planet if ref.mesh.kind == "sun" else cfg.ring_planet
        if spec.mesh_model == "contact":
            out.append(stage_tables(model, ref, settings, faults, cache, instance_cache))
    return out
