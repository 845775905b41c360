"""Build the contact meshes' tables (`MeshTables` of gear_rig/engine/mesh/contact.py) from the rig, the engine's
switches, the instance seed and the tooth faults.

Per contact mesh (gear_rig.model.gears: potential-energy tooth-pair stiffness with thin slices, ISO 1328-1 errors):
- the ideal pair's stiffness k(s) along the path of contact on a grid of POINTS_PER_PITCH points per base pitch,
  scaled so that the mean of the summed pairs over a mesh cycle is exactly the rig's mesh stiffness (the one modal
  analysis uses), or left at the model's own mean for `stiffness_n_per_m: geometry`;
- one stiffness table per damaged tooth (root crack, chip, spall) and per pair of damaged teeth that meet within
  the hunting period (pairs that never mesh get no table);
- each tooth's separation table from its drawn errors (instance seed; ISO 1328-1:2013 class of its gear): the
  errors are linear in a few parameters (pitch offset, profile slope, profile form P2..P5, helix slope), so each
  tooth's table is a combination of basis tables computed once;
- the tooth indices of pair n over the hunting period lcm(z1, z2) and the mesh phase's rate and offset.
"""

from __future__ import annotations

import math

import numpy as np

from gear_rig.engine.mesh.table_types import MeshTables, constant_tables
from gear_rig.model.gears.pair import mesh_phase, pitch_point_s

POINTS_PER_PITCH = 64
FORM_BASIS = 4          # Legendre P2..P5 of gear_rig.model.gears.errors


def recommended_backlash_m(centre_distance_m: float, normal_module_m: float) -> float:
    """Minimum normal backlash recommended for industrial gears (AGMA 2002 / KHK guidance, coarse pitch):
    j_bn,min = 2/3 (0.06 + 0.0005 a + 0.03 m_n) mm, a and m_n in mm."""
    return 2.0 / 3.0 * (0.06 + 0.0005 * centre_distance_m * 1e3 + 0.03 * normal_module_m * 1e3) * 1e-3


def backlash_of(model, k: int) -> float:
    mesh = model.train.meshes[k]
    cfg_mesh = model.config.meshes[mesh.index]
    if cfg_mesh.backlash_m is not None:
        return cfg_mesh.backlash_m
    gi, gj = model.config.gear(mesh.driving_gear), model.config.gear(mesh.driven_gear)
    return recommended_backlash_m(gi.pitch_radius_m + gj.pitch_radius_m, gi.normal_module_m)


def _gear_errors(model, name: str, instance_seed: int):
    """The drawn errors of a gear (None for a perfect gear): rng from (instance seed, the gear's index)."""
    from gear_rig.model.gears.errors import draw_gear_errors
    cfg = model.config
    gear = cfg.gear(name)
    if gear.accuracy_grade is None:
        return None
    index = [g.name for g in cfg.gears].index(name)
    rng = np.random.default_rng(np.random.SeedSequence([int(instance_seed), index]))
    return draw_gear_errors(gear.teeth, gear.pitch_radius_m, gear.normal_module_m, gear.face_width_m,
                            gear.accuracy_grade, rng, transverse_pressure_angle_rad=gear.transverse_pressure_angle_rad)


def _damaged_tooth(defect, pair, gear: int):
    """The gear_rig.model.gears.stiffness Tooth of a resolved ToothDefect on gear 1 or 2 of the pair."""
    from gear_rig.model.gears.stiffness import ContactLoss, RootCrack, Tooth
    if defect.kind == "crack":
        return Tooth(crack=RootCrack(defect.depth_fraction, width_fraction=defect.width_fraction))
    lost = min(1.0, defect.size_mm * 1e-3 / pair.length_of_path_of_contact_m)
    w = defect.width_fraction
    if defect.kind == "chip":       # the tip corner at the face end, broken along a curved line (quarter ellipse)
        return Tooth(contact_loss=(ContactLoss(0.0, w, max(0.0, 1.0 - lost), 1.0, shape="corner"),))
    xi_p = pitch_point_s(pair) / pair.transverse_contact_ratio
    if gear == 2:
        xi_p = 1.0 - xi_p
    lo, hi = max(0.0, xi_p - 0.5 * lost), min(1.0, xi_p + 0.5 * lost)     # an elliptical pit on the pitch line
    return Tooth(contact_loss=(ContactLoss(0.5 - 0.5 * w, 0.5 + 0.5 * w, lo, max(hi, lo + 1e-9), shape="ellipse"),))


def _cycle_mean(k_table: np.ndarray, Q: int) -> float:
    """Mean over one mesh cycle of the summed pairs of a table sampled at s = i / Q and interpolated linearly
    (exactly what the kernel's look-up gives)."""
    trapezoids = 0.5 * (k_table[:-1] + k_table[1:])
    return float(trapezoids.sum() / Q)


def _error_tables(model, k: int, settings, cache: dict, pair, material, fe: float, s: np.ndarray,
                  G: int) -> tuple[np.ndarray, np.ndarray]:
    """(e1 [teeth of the driving gear, G], e2 [teeth of the driven gear, G]): each tooth's separation table along the
    path from its ISO 1328 errors (the instance seed's draw), built from the model's basis tables (the separation is
    linear in the deviation); zeros with settings.tooth_errors off."""
    from gear_rig.model.gears.errors import FlankDeviation
    from gear_rig.model.gears.stiffness import Tooth, pair_tables

    mesh = model.train.meshes[k]
    gi, gj = model.config.gear(mesh.driving_gear), model.config.gear(mesh.driven_gear)
    e1 = np.zeros((gi.teeth, G))
    e2 = np.zeros((gj.teeth, G))
    if not settings.tooth_errors:
        return e1, e2
    for gear, name, out in ((1, gi.name, e1), (2, gj.name, e2)):
        errors = _gear_errors(model, name, settings.instance_seed)
        if errors is None:
            continue
        bkey = ("basis", k, gear)
        if bkey not in cache:
            basis = [FlankDeviation(offset_m=1.0), FlankDeviation(profile_slope_m=1.0),
                     FlankDeviation(helix_slope_m=1.0)]
            basis += [FlankDeviation(profile_form_m=tuple(float(i == j) for i in range(FORM_BASIS)))
                      for j in range(FORM_BASIS)]
            rows = []
            for dev in basis:
                tooth = Tooth(deviation=dev)
                args = (tooth, None) if gear == 1 else (None, tooth)
                rows.append(fe * pair_tables(pair, s, *args, material=material)[1])
            basis_rows = np.array(rows)
            basis_rows.flags.writeable = False
            cache[bkey] = basis_rows
        B = cache[bkey]
        for t in range(out.shape[0]):
            dev = errors.deviation(t)
            coef = np.r_[dev.offset_m, dev.profile_slope_m, dev.helix_slope_m,
                         np.resize(np.asarray(dev.profile_form_m, dtype=float), FORM_BASIS)]
            out[t] = coef @ B
    e1.flags.writeable = False
    e2.flags.writeable = False
    return e1, e2


def tooth_pair_tables(model, k: int, settings, faults, cache: dict | None = None,
                      instance_cache: dict | None = None) -> MeshTables:
    """The MeshTables of contact mesh k with tooth-pair tables (module docstring). cache: the model's
    fault-independent tables; instance_cache: one engine's tooth-error tables (they depend on its instance seed, not
    on the faults, so a fault change does not draw the errors again)."""
    from gear_rig.model.gears.pair import material_of, model_units, pair_of
    from gear_rig.model.gears.stiffness import pair_tables

    cache = {} if cache is None else cache
    cfg = model.config
    mesh = model.train.meshes[k]
    gi, gj = cfg.gear(mesh.driving_gear), cfg.gear(mesh.driven_gear)
    pair = pair_of(cfg, gi.name, gj.name)
    material = material_of(cfg, gi)
    fk, fe = model_units(pair, mesh.element)
    Q = POINTS_PER_PITCH
    eps = pair.total_contact_ratio
    G = int(math.ceil(eps * Q)) + 2
    s = np.arange(G) / Q
    key = ("ideal", k)
    if key not in cache:
        k_ideal = fk * pair_tables(pair, s, material=material)[0]
        k_ideal[s >= eps] = 0.0
        k_ideal.flags.writeable = False          # shared by every engine of this model (see build_mesh_tables)
        cache[key] = k_ideal
    k_ideal = cache[key]
    mean = _cycle_mean(k_ideal, Q)
    scale = mesh.stiffness_n_per_m / mean

    # damaged teeth: one stiffness table per variant combination
    defects = [d for d in (faults.tooth_defects if faults is not None else ()) if d.gear in (gi.name, gj.name)]
    v1 = np.zeros(gi.teeth, dtype=np.int64)
    v2 = np.zeros(gj.teeth, dtype=np.int64)
    teeth1, teeth2 = [None], [None]
    for d in defects:
        if d.gear == gi.name:
            teeth1.append(_damaged_tooth(d, pair, 1))
            v1[d.tooth] = len(teeth1) - 1
        else:
            teeth2.append(_damaged_tooth(d, pair, 2))
            v2[d.tooth] = len(teeth2) - 1

    # tooth errors: per-tooth separation tables from basis tables (the separation is linear in the deviation)
    instance_cache = {} if instance_cache is None else instance_cache
    ekey = ("errors", k, settings.tooth_errors, settings.instance_seed)
    if ekey not in instance_cache:
        instance_cache[ekey] = _error_tables(model, k, settings, cache, pair, material, fe, s, G)
    e1, e2 = instance_cache[ekey]

    # mesh phase and the teeth of each pair over the hunting period
    r_j = model.train.speed_ratio[gj.shaft]
    rate, offset, sigma = mesh_phase(model, k)             # pitches per radian of (signed) input angle
    s_p = pitch_point_s(pair)
    hunt = math.lcm(gi.teeth, gj.teeth)
    n = np.arange(hunt)
    t1map = np.mod(-sigma * n, gi.teeth).astype(np.int64)
    # the driven tooth at the pitch point with pair n: from the rigid kinematics at n = 0 and n = 1 (one tooth on
    # per pair), then exactly one step per pair (rounding every pair would flip at half-tooth ties)
    position = [(mesh.azimuth_rad + math.pi - r_j * (m + s_p - offset) / rate) * gj.teeth / (2 * math.pi)
                for m in (0, 1)]
    step = int(round(position[1] - position[0]))
    t2map = np.mod(int(round(position[0])) + step * n, gj.teeth).astype(np.int64)

    # stiffness tables of the variant combinations that mesh: over the hunting period tooth t1 meets only the teeth
    # t2 = t1map/t2map give (46 of 23 x 46 pairs on a 23/46 mesh), so only those combinations are computed; the
    # others are never looked up (the kernel indexes v1[t1] * nv2 + v2[t2] through the same maps) and stay zero
    meets = set(zip(v1[t1map].tolist(), v2[t2map].tolist(), strict=True))
    tables = []
    for i1, t1 in enumerate(teeth1):
        for i2, t2 in enumerate(teeth2):
            if t1 is None and t2 is None:
                tables.append(k_ideal * scale)
            elif (i1, i2) not in meets:
                tables.append(np.zeros_like(k_ideal))
            else:
                kt = fk * pair_tables(pair, s, t1, t2, material=material)[0]
                kt[s >= eps] = 0.0
                tables.append(kt * scale)
    k_tables = np.array(tables)
    backlash = backlash_of(model, k) if settings.contact_loss else math.inf
    return MeshTables(k, 1, mesh.stiffness_n_per_m, mesh.damping_n_s_per_m, backlash, settings.contact_loss,
                      phase_rate=rate, phase_offset=offset % hunt, period=hunt, epsilon_gamma=eps,
                      points_per_pitch=Q, k_tables=k_tables, v1=v1, v2=v2, e1=e1, e2=e2, t1map=t1map, t2map=t2map)


def build_mesh_tables(model, settings, faults=None, cache: dict | None = None,
                      instance_cache: dict | None = None) -> list[MeshTables]:
    """One MeshTables per mesh whose rig-file mesh_model is 'contact' (none when settings.mesh_physics is
    'linear'), in mesh order. `cache` (a dict) keeps the fault-independent tables between calls: the healthy pair's
    stiffness and the error basis, which depend on the gear geometry only (not on faults, settings or the instance
    seed); the engine shares one per model (`gear_rig.engine.mesh.contact.table_cache`). `instance_cache` keeps one
    engine's tooth-error tables, so a fault change does not draw them again."""
    if settings.mesh_physics == "linear":
        return []
    out = []
    for k, mesh in enumerate(model.train.meshes):
        cfg_mesh = model.config.meshes[mesh.index]
        if cfg_mesh.mesh_model != "contact":
            continue
        if cfg_mesh.tooth_stiffness == "constant" or not settings.mesh_fluctuation:
            backlash = backlash_of(model, k) if settings.contact_loss else math.inf
            out.append(constant_tables(model, k, backlash, settings.contact_loss))
        else:
            out.append(tooth_pair_tables(model, k, settings, faults, cache, instance_cache))
    return out
