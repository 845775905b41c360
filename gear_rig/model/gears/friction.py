"""Sliding friction of a gear pair's teeth: its direction reverses at the pitch point, its lever arms move along
the line of action, and for a helical pair each slice of the contact line reverses on its own, so the reversal is
spread over the overlap (Velex & Cahouet 2000, "Experimental and numerical investigations on the influence of tooth
friction in spur and helical gear dynamics", J. Mech. Des. 122, 515-522; Vaishya & Singh 2001, "Sliding
friction-induced non-linearity and parametric effects in gear dynamics", JSV 248(4), 671-694).

A slice of a pair in contact at path coordinate u (base pitches from the start of contact A) carries the normal load
dN; gear 1's surface slides over gear 2's at v_s = |w_1| rho_1 - |w_2| rho_2, rho_i = `roll_length_m(i, u)` the
distance from gear i's base tangent point T_i to the contact, so sgn(v_s) = sgn(u - u_p) (u_p the pitch point: pure
rolling there, gear 2's surface faster before it, in the approach). Coulomb friction mu dN opposes the sliding, in
the transverse plane along the common tangent t = sgn(w_1) z x l (l the transverse line of action, from T_1 to T_2):
  on gear 1  the force  -mu dN sgn(v_s) t at its centre  and the torque  -sgn(w_1) mu dN sgn(v_s) rho_1  about z,
  on gear 2  the force  +mu dN sgn(v_s) t                and the torque  -sgn(w_1) mu dN sgn(v_s) rho_2,
rho_2 = T_1T_2 - rho_1, so the mesh's friction load is two signals, S = sum mu dN sgn(v_s) and M = sum mu dN
sgn(v_s) rho_1 over all slices in contact (`FrictionShape` per unit load and friction coefficient). The normal load
is shared between the slices in proportion to their stiffness (the quasi-static load sharing of the tooth-pair
model, gear_rig.model.gears.stiffness; the separations of tooth errors are left out of the sharing). Assumptions:
drive flank; no friction-induced tilting moments (the slices' axial offsets); the coefficient is the same on every
slice (no dependence on the sliding speed, which Benedict & Kelley's law would add).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from gear_rig.model.gears.geometry import PairGeometry
from gear_rig.model.gears.pair import pitch_point_s
from gear_rig.model.gears.stiffness import DEFAULT_SLICES, HEALTHY, _strip_stiffness
from gear_rig.model.gears.tooth_compliance import STEEL, Material


@dataclass(frozen=True, eq=False)
class FrictionShape:
    """Per unit normal load of the mesh and unit friction coefficient, over one mesh cycle at phases `phase`
    (base pitches, one cycle): sliding = sum dN sgn(v_s) / N (1), arm_m = sum dN sgn(v_s) rho_1 / N (m);
    line_of_action_m = T_1T_2 (m)."""

    phase: np.ndarray
    sliding: np.ndarray
    arm_m: np.ndarray
    line_of_action_m: float


@functools.lru_cache(maxsize=64)     # a pure function of hashable geometry: every run of a fleet asks for the same
def friction_shape(pair: PairGeometry, points_per_pitch: int = 64, *, material: Material = STEEL,
                   n_slices: int = DEFAULT_SLICES) -> FrictionShape:
    """The friction signals of an ideal pair per unit load (module docstring) at points_per_pitch phases of a mesh
    cycle: the pairs in contact at phase theta are at path coordinates theta + n, n = 0, 1, ..."""
    q = int(points_per_pitch)
    if q < 4:
        raise ValueError(f"points_per_pitch must be >= 4, got {points_per_pitch!r}")
    theta = np.arange(q) / q
    pairs = int(math.ceil(pair.total_contact_ratio)) + 1
    s = (theta[:, None] + np.arange(pairs)[None, :]).ravel()
    k, u, _ = _strip_stiffness(pair, s, HEALTHY, HEALTHY, int(n_slices), material, (None, None), 24)
    sign = np.sign(u - pitch_point_s(pair))
    rho1 = np.asarray(pair.roll_length_m(1, u))
    total = k.sum(axis=1).reshape(q, pairs).sum(axis=1)
    sliding = (k * sign).sum(axis=1).reshape(q, pairs).sum(axis=1) / total
    arm = (k * sign * rho1).sum(axis=1).reshape(q, pairs).sum(axis=1) / total
    length = float(pair.roll_length_m(1, 0.0) + pair.roll_length_m(2, 0.0))
    for a in (theta, sliding, arm):
        a.setflags(write=False)     # shared by the cache
    return FrictionShape(theta, sliding, arm, length)
