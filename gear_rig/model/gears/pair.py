"""The rig's gear pairs as `PairGeometry` and the potential-energy stiffness in the units of the model's mesh element.

The model's mesh deflection is the seed's p = a . q: the transverse line-of-action deflection times cos(b), b the
helix angle of the element's line of action (the base helix angle beta_b for the consistent element, the flank
normal; the reference beta for the seed's `paper` element), and its mesh stiffness k is along that direction. The
tooth-stiffness modules (gear_rig.model.gears.stiffness) work in the transverse plane, so
  k_model = k_transverse / cos^2(b),   e_model = e_transverse cos(b)
(the projection the element makes; for the consistent element it is `normal_stiffness_n_per_m`). Material: the
driving gear's shaft material (both gears are taken of one material).
"""

from __future__ import annotations

import dataclasses
import functools
import math

from gear_rig.model.gears.geometry import PairGeometry
from gear_rig.model.gears.tooth_compliance import SAINSOT_HF_RANGE, Material, max_crack_depth_fraction


def _geometry(gi, gj) -> PairGeometry:
    widths = [g.face_width_m for g in (gi, gj)]
    if any(w is None for w in widths):
        missing = [g.name for g in (gi, gj) if g.face_width_m is None]
        raise ValueError(f"the tooth stiffness needs face_width_m of {', '.join(missing)}")
    teeth = PairGeometry(
        teeth_1=gi.teeth, teeth_2=gj.teeth, normal_module_m=gi.normal_module_m,
        normal_pressure_angle_rad=gi.normal_pressure_angle_rad, helix_angle_rad=gi.helix_angle_rad,
        face_width_m=min(widths), addendum_coefficient=gi.addendum_coefficient,
        dedendum_coefficient=gi.dedendum_coefficient, root_radius_coefficient=gi.root_radius_coefficient,
        profile_shift_1=gi.profile_shift, profile_shift_2=gj.profile_shift)
    return dataclasses.replace(teeth, bore_radius_1_m=_body_bore(teeth, 1, gi),
                               bore_radius_2_m=_body_bore(teeth, 2, gj))


def _body_bore(pair: PairGeometry, gear: int, g) -> float | None:
    """The bore radius of a rig gear's body for the fillet-foundation term: None when the bore reaches the root
    circle (a pinion cut on its shaft, e.g. the default rig's gear1: 54.95 mm root on a 55 mm shaft); a bore of 0
    (a solid body) stands at the deepest body Sainsot et al.'s fit covers (h_f = 7)."""
    if g.bore_diameter_m is None:
        return None
    rf = pair.root_radius_m(gear)
    r = 0.5 * g.bore_diameter_m
    if r >= rf:
        return None
    return max(r, rf / SAINSOT_HF_RANGE[1])


def material_of(cfg, gear) -> Material:
    mat = cfg.shaft(gear.shaft).material
    nu = mat.youngs_modulus_pa / (2.0 * mat.shear_modulus_pa) - 1.0
    return Material(mat.youngs_modulus_pa, nu)


@functools.lru_cache(maxsize=64)
def _pair_cached(gi, gj) -> PairGeometry:
    return _geometry(gi, gj)


def pair_of(cfg, driving: str, driven: str) -> PairGeometry:
    """The PairGeometry of two meshing gears of the rig, `driving` as gear 1 (ValueError on bad geometry)."""
    return _pair_cached(cfg.gear(driving), cfg.gear(driven))


def model_units(pair: PairGeometry, element: str = "consistent") -> tuple[float, float]:
    """(stiffness factor, separation factor): k_model = f_k k_transverse, e_model = f_e e_transverse, for the mesh
    element `element` (its line of action is inclined at beta_b, or at beta for `paper`)."""
    c = math.cos(pair.helix_angle_rad if element == "paper" else pair.base_helix_angle_rad)
    return 1.0 / (c * c), c


def mean_mesh_stiffness_of(cfg, mesh) -> float:
    """The potential-energy model's mean mesh stiffness (N/m, model units) of a rig-file mesh (gear_a as gear 1)."""
    from gear_rig.model.gears.stiffness import mean_mesh_stiffness_n_per_m
    pair = pair_of(cfg, mesh.gear_a, mesh.gear_b)
    return model_units(pair, mesh.element)[0] * mean_mesh_stiffness_n_per_m(pair, material=material_of(
        cfg, cfg.gear(mesh.gear_a)))


def _meshes_of(model, gear: str):
    return [m for m in model.train.meshes if gear in (m.driving_gear, m.driven_gear)]


def path_of_contact_m(model, gear: str) -> float:
    """Length of the path of contact of the (first) mesh the gear is in (m)."""
    m = _meshes_of(model, gear)[0]
    return pair_of(model.config, m.driving_gear, m.driven_gear).length_of_path_of_contact_m


def contact_face_width_m(model, gear: str) -> float:
    """The face width in contact of the (first) mesh the gear is in (the narrower gear's; m)."""
    m = _meshes_of(model, gear)[0]
    return pair_of(model.config, m.driving_gear, m.driven_gear).face_width_m


@functools.lru_cache(maxsize=64)
def _limits(cfg, gear: str, meshes: tuple) -> dict:
    depth, size = 1.0, math.inf
    for driving, driven in meshes:
        pair = pair_of(cfg, driving, driven)
        depth = min(depth, max_crack_depth_fraction(pair, 1 if gear == driving else 2))
        size = min(size, pair.length_of_path_of_contact_m * 1e3)
    return {"depth_fraction": depth, "size_mm": size}


def tooth_size_limits(model, gear: str) -> dict:
    """The largest root crack (depth fraction) and profile length (mm) a tooth of `gear` takes in its meshes."""
    return _limits(model.config, gear, tuple((m.driving_gear, m.driven_gear) for m in _meshes_of(model, gear)))


def pitch_point_s(pair: PairGeometry) -> float:
    """Path coordinate (transverse base pitches from the start of contact) of the pitch point."""
    t1_to_c = pair.base_radius_m(1) * math.tan(pair.working_transverse_pressure_angle_rad)
    return (t1_to_c - pair.start_of_contact_from_t1_m) / pair.transverse_base_pitch_m


def mesh_phase(model, k: int) -> tuple[float, float, float]:
    """(rate, offset, sigma) of mesh k's phase in base pitches, theta = rate x input angle + offset, the convention
    of the engine's contact meshes: theta - n is pair n's path coordinate, pair n has its driving tooth at the
    pitch point when theta = n + s_pitch; sigma = the driving gear's rotation sense for a positive input speed
    in the configured drive direction (theta grows with it)."""
    mesh = model.train.meshes[k]
    cfg = model.config
    gi, gj = cfg.gear(mesh.driving_gear), cfg.gear(mesh.driven_gear)
    r_i = model.train.speed_ratio[gi.shaft]
    d = cfg.drive.direction
    sigma = math.copysign(1.0, r_i * d)
    rate = gi.teeth * abs(r_i) * d / (2 * math.pi)
    s_p = pitch_point_s(pair_of(cfg, gi.name, gj.name))
    return rate, s_p - sigma * gi.teeth * mesh.azimuth_rad / (2 * math.pi), sigma


def mesh_stiffness_series(model, k: int, orders: int = 8) -> tuple[tuple[int, float, float], ...]:
    """The ideal pair's mesh stiffness of mesh k as a cosine series in the mesh angle phi_m = driving teeth x the
    driving shaft's (signed) angle: K / mean(K) - 1 = sum_n A_n cos(n phi_m + psi_n), as (n, A_n, psi_n) for
    n = 1..orders (the frequency-domain loaded transmission error of a contact mesh; the phase is the engine's).
    Cached per rig configuration."""
    return _series(model.config, k, orders)


@functools.lru_cache(maxsize=32)
def _series(cfg, k: int, orders: int) -> tuple[tuple[int, float, float], ...]:
    import types

    import numpy as np

    from gear_rig.model.gears.stiffness import mesh_stiffness_n_per_m
    from gear_rig.model.geartrain import resolve_gear_train
    model = types.SimpleNamespace(config=cfg, train=resolve_gear_train(cfg))
    mesh = model.train.meshes[k]
    pair = pair_of(cfg, mesh.driving_gear, mesh.driven_gear)
    n_points = 1024
    theta = np.arange(n_points) / n_points
    ms = mesh_stiffness_n_per_m(pair, theta, material=material_of(cfg, cfg.gear(mesh.driving_gear)))
    ratio = ms.k_n_per_m / ms.k_n_per_m.mean() - 1.0
    c = np.fft.rfft(ratio) / n_points            # ratio(theta) = sum_n 2 Re(c_n e^{i 2 pi n theta})
    _, offset, sigma = mesh_phase(model, k)
    # 2 pi theta = sigma phi_m + 2 pi offset, so 2 |c_n| cos(2 pi n theta + arg c_n) = A_n cos(n phi_m + psi_n)
    # with psi_n = sigma (arg c_n + 2 pi n offset)  (cos(sigma x) = cos(x))
    return tuple((n, float(2 * abs(c[n])), sigma * (float(np.angle(c[n])) + 2 * math.pi * n * offset))
                 for n in range(1, orders + 1))
