"""The helical mesh element (seed eqs. 3, 4, 16-17) and benchmarks item 6 with its base-radius invariant.

Two elements (issue 13, defect 4): the default `consistent` one (lever arms at the pitch point) and the seed's
`paper` one (lever arms at each gear's own base-circle tangent point). The tests above the rigid-motion section
hold for both; the rigid-motion section shows that only the consistent element is free of strain under every
rigid motion of the pair, and that the paper element's error is C sin(alpha_t) sin(beta) per radian."""

import dataclasses
import math

import numpy as np
import pytest
import scipy.linalg

from gear_rig.analysis.modal import modal_analysis, undamped_basis
from gear_rig.model.assembly import assemble
from gear_rig.model.config_load import load_config
from gear_rig.model.dofmap import DIRECTIONS
from gear_rig.model.elements.mesh import line_of_action, mesh_stiffness, mesh_vector
from gear_rig.model.geartrain import ResolvedMesh

from rigs import DEFAULT_RIG, config_from_dict, gear_pair_dict, mutated

SIGNS = (1, -1)
AZIMUTHS_DEG = (0.0, 30.0, 180.0, 275.0)
HELIX_DEG = (20.0, -20.0, 0.0)

TEETH_I, TEETH_J, MODULE, PHI_N = 23, 46, 0.0025, math.radians(20.0)
X_I, Y_I, Z_I, TX_I, TY_I, TZ_I, X_J, Y_J, Z_J, TX_J, TY_J, TZ_J = range(12)
AXIAL_AND_TILT = [Z_I, TX_I, TY_I, Z_J, TX_J, TY_J]


def _pair(sign, azimuth_deg, helix_deg, stiffness=3.1e8, element="consistent"):
    """A ResolvedMesh with consistent geometry; also returns pitch radii and the centre distance."""
    beta = math.radians(helix_deg)
    phi_t = math.atan(math.tan(PHI_N) / math.cos(beta))
    rp_i = TEETH_I * MODULE / (2 * math.cos(beta))
    rp_j = TEETH_J * MODULE / (2 * math.cos(beta))
    rb_i, rb_j = rp_i * math.cos(phi_t), rp_j * math.cos(phi_t)
    mesh = ResolvedMesh(name="m", index=0, driving_gear="gi", driven_gear="gj", helix_rad=beta,
                        azimuth_rad=math.radians(azimuth_deg), sign=sign, transverse_pressure_angle_rad=phi_t,
                        base_radius_driving_m=rb_i, base_radius_driven_m=rb_j, stiffness_n_per_m=stiffness,
                        damping_n_s_per_m=0.0, driving_teeth=TEETH_I, element=element)
    centre = (rb_i + rb_j) / math.cos(phi_t)
    return mesh, (rp_i, rp_j), centre


def _rigid_rotation_about_gear_i(alpha, centre, d=1e-3):
    """Both gears turn by d about z through gear i's centre; gear j's centre moves by d z x c."""
    X = np.zeros(12)
    X[TZ_I] = X[TZ_J] = d
    X[X_J], X[Y_J] = -d * centre * math.sin(alpha), d * centre * math.cos(alpha)
    return X


CASES = [(s, a, h) for s in SIGNS for a in AZIMUTHS_DEG for h in HELIX_DEG]
ELEMENTS = ("consistent", "paper")


@pytest.mark.parametrize("element", ELEMENTS)
@pytest.mark.parametrize("sign,azimuth_deg,helix_deg", CASES)
def test_rigid_rotation_of_the_pair_does_not_strain_the_mesh(sign, azimuth_deg, helix_deg, element):
    mesh, _, centre = _pair(sign, azimuth_deg, helix_deg, element=element)
    a = mesh_vector(mesh)
    X = _rigid_rotation_about_gear_i(mesh.azimuth_rad, centre)
    assert abs(a @ X) < 1e-12 * np.linalg.norm(a) * np.linalg.norm(X)


@pytest.mark.parametrize("sign,azimuth_deg,helix_deg", CASES)
def test_with_pitch_radii_the_rigid_rotation_strains_the_mesh(sign, azimuth_deg, helix_deg):
    mesh, (rp_i, rp_j), centre = _pair(sign, azimuth_deg, helix_deg)
    a = line_of_action(mesh.helix_rad, mesh.psi_rad, mesh.sign, rp_i, rp_j)
    X = _rigid_rotation_about_gear_i(mesh.azimuth_rad, centre)
    # scale: the torsional part alone, |a_tz,i d| + |a_tz,j d|; with pitch radii p is (1 - cos phi_t) of it
    torsional = np.abs(a[[TZ_I, TZ_J]]) @ np.abs(X[[TZ_I, TZ_J]])
    assert abs(a @ X) > 0.5 * (1 - math.cos(mesh.transverse_pressure_angle_rad)) * torsional


@pytest.mark.parametrize("element", ELEMENTS)
@pytest.mark.parametrize("sign,azimuth_deg,helix_deg", CASES)
def test_tooth_ratio_rotation_does_not_strain_the_mesh(sign, azimuth_deg, helix_deg, element):
    mesh, _, _ = _pair(sign, azimuth_deg, helix_deg, element=element)
    a = mesh_vector(mesh)
    X = np.zeros(12)
    X[TZ_I] = 1e-3
    X[TZ_J] = -1e-3 * mesh.base_radius_driving_m / mesh.base_radius_driven_m
    assert abs(a @ X) < 1e-12 * np.linalg.norm(a) * np.linalg.norm(X)
    # and turning both the same way does strain it: the two torsional terms then add
    X[TZ_J] = -X[TZ_J]
    assert abs(a @ X) == pytest.approx(np.abs(a) @ np.abs(X), rel=1e-12)


@pytest.mark.parametrize("element", ELEMENTS)
@pytest.mark.parametrize("sign,azimuth_deg,helix_deg", CASES)
@pytest.mark.parametrize("direction", ["x", "y", "z"])
def test_equal_translations_do_not_strain_the_mesh(sign, azimuth_deg, helix_deg, direction, element):
    a = mesh_vector(_pair(sign, azimuth_deg, helix_deg, element=element)[0])
    X = np.zeros(12)
    k = DIRECTIONS.index(direction)
    X[k] = X[6 + k] = 1e-4
    assert abs(a @ X) < 1e-12 * np.linalg.norm(a) * np.linalg.norm(X)


@pytest.mark.parametrize("element", ELEMENTS)
@pytest.mark.parametrize("sign", SIGNS)
@pytest.mark.parametrize("azimuth_deg", AZIMUTHS_DEG)
def test_spur_mesh_couples_no_axial_or_tilt_dof(sign, azimuth_deg, element):
    mesh, _, _ = _pair(sign, azimuth_deg, 0.0, element=element)
    a = mesh_vector(mesh)
    assert np.all(np.abs(a[AXIAL_AND_TILT]) < 1e-15 * np.max(np.abs(a)))
    K = mesh_stiffness(mesh)
    assert np.all(np.abs(K[AXIAL_AND_TILT, :]) < 1e-12 * np.max(np.abs(K)))
    assert np.all(np.abs(K[:, AXIAL_AND_TILT]) < 1e-12 * np.max(np.abs(K)))


@pytest.mark.parametrize("element", ELEMENTS)
@pytest.mark.parametrize("sign", SIGNS)
@pytest.mark.parametrize("azimuth_deg", AZIMUTHS_DEG)
def test_flipping_the_hand_flips_axial_and_tilt_entries_only(sign, azimuth_deg, element):
    a_left = mesh_vector(_pair(sign, azimuth_deg, 20.0, element=element)[0])
    a_right = mesh_vector(_pair(sign, azimuth_deg, -20.0, element=element)[0])
    others = [k for k in range(12) if k not in AXIAL_AND_TILT]
    np.testing.assert_allclose(a_right[AXIAL_AND_TILT], -a_left[AXIAL_AND_TILT], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(a_right[others], a_left[others], rtol=1e-12, atol=1e-15)
    assert np.max(np.abs(a_left[AXIAL_AND_TILT])) > 0.1 * np.max(np.abs(a_left))  # the flip is not 0 -> 0


@pytest.mark.parametrize("element", ELEMENTS)
@pytest.mark.parametrize("sign,azimuth_deg,helix_deg", CASES)
def test_free_pair_in_torsion_benchmark_6(sign, azimuth_deg, helix_deg, element):
    mesh, (rp_i, rp_j), _ = _pair(sign, azimuth_deg, helix_deg, element=element)
    j1, j2 = 2.3e-4, 3.7e-3
    a = mesh_vector(mesh)
    a_t = a[[TZ_I, TZ_J]]
    beta = mesh.line_of_action_helix_rad
    # a_t = r_b cos(b) (times sgn): b = beta_b (consistent, the flank normal) or the seed's beta (paper)
    np.testing.assert_allclose(np.abs(a_t), [mesh.base_radius_driving_m * math.cos(beta),
                                             mesh.base_radius_driven_m * math.cos(beta)], rtol=1e-12)
    K = mesh_stiffness(mesh)[np.ix_([TZ_I, TZ_J], [TZ_I, TZ_J])]
    w2 = scipy.linalg.eigh(K, np.diag([j1, j2]), eigvals_only=True)
    expected = mesh.stiffness_n_per_m * (a_t[0] ** 2 / j1 + a_t[1] ** 2 / j2)
    assert abs(w2[0]) < 1e-10 * expected
    assert w2[1] == pytest.approx(expected, rel=1e-10)


@pytest.mark.parametrize("sign,azimuth_deg,helix_deg", CASES[:6])
def test_mesh_stiffness_is_symmetric_rank_one(sign, azimuth_deg, helix_deg):
    mesh, _, _ = _pair(sign, azimuth_deg, helix_deg)
    K = mesh_stiffness(mesh)
    a = mesh_vector(mesh)
    np.testing.assert_allclose(K, mesh.stiffness_n_per_m * np.outer(a, a), rtol=1e-12, atol=0)
    assert np.max(np.abs(K - K.T)) == pytest.approx(0.0, abs=1e-12 * np.max(np.abs(K)))
    sv = np.linalg.svd(K, compute_uv=False)
    assert sv[1] < 1e-12 * sv[0]
    assert sv[0] == pytest.approx(mesh.stiffness_n_per_m * (a @ a), rel=1e-12)


def test_psi_follows_eq_3():
    for azimuth_deg in AZIMUTHS_DEG:
        plus, _, _ = _pair(1, azimuth_deg, 20.0)
        minus, _, _ = _pair(-1, azimuth_deg, 20.0)
        phi_t, alpha = plus.transverse_pressure_angle_rad, plus.azimuth_rad
        assert plus.psi_rad == pytest.approx(alpha - phi_t, abs=1e-14)
        assert minus.psi_rad == pytest.approx(alpha + phi_t - math.pi, abs=1e-14)


# --- assembled level ------------------------------------------------------------------------------------------

def _gear_train_rotation(model):
    q = np.zeros(model.n_dof)
    tz = DIRECTIONS.index("theta_z")
    for name in model.dofs.shaft_names:
        dofs = model.dofs.shaft_dofs(name)
        q[dofs[tz::6]] = model.train.speed_ratio[name]
    return q


def _assembled_models():
    yield "default", assemble(load_config(DEFAULT_RIG))
    for azimuth in (0.0, 30.0, 200.0):
        for direction in ("ccw", "cw"):
            yield f"pair-{azimuth}-{direction}", assemble(config_from_dict(
                gear_pair_dict(azimuth_deg=azimuth, direction=direction)))


@pytest.mark.parametrize("label,model", list(_assembled_models()), ids=lambda v: v if isinstance(v, str) else "")
def test_gear_train_rotation_is_in_the_null_space_of_K(label, model):
    q = _gear_train_rotation(model)
    K = model.K
    assert np.linalg.norm(K @ q) < 1e-10 * np.linalg.norm(K, 2) * np.linalg.norm(q)
    # each mesh on its own sees no deflection (scale: the sum of its torsional terms' magnitudes)
    V = model.mesh_vectors
    assert np.all(np.abs(V @ q) < 1e-12 * (np.abs(V) @ np.abs(q)))
    # turning every shaft the same way (against the tooth ratio) strains every mesh fully
    q_bad = np.abs(q)
    np.testing.assert_allclose(np.abs(V @ q_bad), np.abs(V) @ q_bad, rtol=1e-12)


@pytest.mark.parametrize("label,model", list(_assembled_models()), ids=lambda v: v if isinstance(v, str) else "")
def test_assembled_model_has_exactly_one_rigid_body_mode(label, model):
    assert undamped_basis(model).rigid_body_modes == 1


# --- rigid motions of the whole pair (issue 13, defect 4) -------------------------------------------------------

RIGID_HELIX_DEG = (0.0, 8.0, 20.0, 35.0, -8.0, -20.0, -35.0)   # > 0: gear i left-handed, < 0: right-handed
RIGID_AZIMUTHS_DEG = (0.0, 30.0, 135.0, 180.0, 275.0)
RIGID_CASES = [(s, a, h) for s in SIGNS for a in RIGID_AZIMUTHS_DEG for h in RIGID_HELIX_DEG]
MOTIONS = [(kind, axis) for kind in ("translation", "rotation") for axis in range(3)]
PIVOT_M = np.array([0.013, -0.021, 0.04])   # any point: a rotation about it is a rotation plus a translation


def _rigid_motion(centre_m, azimuth_rad, translation, rotation, pivot=PIVOT_M):
    """X of both gears moving as one rigid body, u = v + w x (O - pivot) and theta = w, with gear i's centre at the
    origin and gear j's at C (cos alpha, sin alpha, 0): both in one plane, as meshing gears are."""
    centres = (np.zeros(3), centre_m * np.array([math.cos(azimuth_rad), math.sin(azimuth_rad), 0.0]))
    X = np.zeros(12)
    for k, o in enumerate(centres):
        X[6 * k:6 * k + 3] = translation + np.cross(rotation, o - pivot)
        X[6 * k + 3:6 * k + 6] = rotation
    return X


def _unit(kind, axis, size=1.0):
    e = np.zeros(3)
    e[axis] = size
    return (e, np.zeros(3)) if kind == "translation" else (np.zeros(3), e)


@pytest.mark.parametrize("kind,axis", MOTIONS, ids=[f"{k}-{'xyz'[a]}" for k, a in MOTIONS])
@pytest.mark.parametrize("sign,azimuth_deg,helix_deg", RIGID_CASES)
def test_consistent_element_is_unstrained_by_every_rigid_motion(sign, azimuth_deg, helix_deg, kind, axis):
    mesh, _, centre = _pair(sign, azimuth_deg, helix_deg, element="consistent")
    a = mesh_vector(mesh)
    X = _rigid_motion(centre, mesh.azimuth_rad, *_unit(kind, axis, 1e-3))
    assert abs(a @ X) <= 1e-12 * (np.abs(a) @ np.abs(X))


def _tangent_points(mesh, centre):
    """Each gear's base-circle tangent point on the line of action (world frame, gear i at the origin)."""
    psi, s = mesh.psi_rad, mesh.sign
    radial = np.array([math.cos(psi), math.sin(psi), 0.0])
    o_j = centre * np.array([math.cos(mesh.azimuth_rad), math.sin(mesh.azimuth_rad), 0.0])
    return s * mesh.base_radius_driving_m * radial, o_j - s * mesh.base_radius_driven_m * radial


@pytest.mark.parametrize("sign,azimuth_deg,helix_deg", RIGID_CASES)
def test_paper_element_reports_c_sin_alpha_t_sin_beta_per_radian_of_common_tilt(sign, azimuth_deg, helix_deg):
    """The seed's element takes the lever arms at two points, T_i and T_j, C sin(alpha_t) apart on the line of
    action, so a rigid rotation w of the pair reads p = w . ((T_i - T_j) x n); translations stay exact."""
    mesh, _, centre = _pair(sign, azimuth_deg, helix_deg, element="paper")
    a = mesh_vector(mesh)
    per_rad = np.array([a @ _rigid_motion(centre, mesh.azimuth_rad, *_unit("rotation", k)) for k in range(3)])
    t_i, t_j = _tangent_points(mesh, centre)
    n = a[:3]
    np.testing.assert_allclose(per_rad, np.cross(t_i - t_j, n), rtol=0, atol=1e-12 * centre)
    expected = centre * math.sin(mesh.transverse_pressure_angle_rad) * math.sin(abs(mesh.helix_rad))
    assert math.hypot(per_rad[0], per_rad[1]) == pytest.approx(expected, rel=1e-9, abs=1e-15)
    assert abs(per_rad[2]) < 1e-12 * centre      # none about z: the base radii make the torsion exact
    # the two tangent points really are on the line of action, C sin(alpha_t) apart
    assert np.linalg.norm(t_i - t_j) == pytest.approx(centre * math.sin(mesh.transverse_pressure_angle_rad),
                                                      rel=1e-12)
    for kind, axis in MOTIONS[:3]:
        assert abs(a @ _rigid_motion(centre, mesh.azimuth_rad, *_unit(kind, axis))) < 1e-12


def test_consistent_and_paper_differ_in_the_helix_angle_and_the_tilt_terms():
    """The consistent element is the seed's eq. 17 with the base helix angle beta_b in place of beta in its
    translations and torsion (the flank normal; issue 20 item 4), and its own tilt lever arms."""
    for sign, azimuth_deg, helix_deg in RIGID_CASES:
        mesh = _pair(sign, azimuth_deg, helix_deg, element="consistent")[0]
        c = mesh_vector(mesh)
        p = mesh_vector(_pair(sign, azimuth_deg, helix_deg, element="paper")[0])
        p_b = line_of_action(mesh.base_helix_rad, mesh.psi_rad, sign, mesh.base_radius_driving_m,
                             mesh.base_radius_driven_m)
        same = [X_I, Y_I, Z_I, TZ_I, X_J, Y_J, Z_J, TZ_J]
        np.testing.assert_allclose(c[same], p_b[same], rtol=1e-12, atol=1e-15)
        assert math.tan(abs(mesh.base_helix_rad)) == pytest.approx(math.tan(math.radians(abs(helix_deg)))
                                                                   * math.cos(mesh.transverse_pressure_angle_rad))
        if helix_deg:
            assert np.max(np.abs(c[same] - p[same])) > 1e-3
            assert np.max(np.abs(c[[TX_I, TY_I, TX_J, TY_J]] - p[[TX_I, TY_I, TX_J, TY_J]])) > 1e-4
        else:
            np.testing.assert_allclose(c[same], p[same], rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("direction", ["ccw", "cw"])
def test_default_rig_mesh12_paper_error_is_the_issue_figure(direction):
    """mesh12 of the default rig (C = 91.8 mm, alpha_t = 21.2 deg, beta = 20 deg): the paper element reads
    -10.6 mm about x, +-4.1 mm about y and 0 about z per radian of common rotation (11.3 mm/rad); the default
    element reads 0."""
    cfg = load_config(DEFAULT_RIG)
    cfg = dataclasses.replace(cfg, drive=dataclasses.replace(cfg.drive, direction=1 if direction == "ccw" else -1))
    consistent = assemble(cfg).train.meshes[0]
    paper = dataclasses.replace(consistent, element="paper")
    cos_t = math.cos(consistent.transverse_pressure_angle_rad)
    centre = (consistent.base_radius_driving_m + consistent.base_radius_driven_m) / cos_t
    for mesh, expected in ((paper, (-10.6e-3, 4.1e-3, 0.0)), (consistent, (0.0, 0.0, 0.0))):
        a = mesh_vector(mesh)
        per_rad = [a @ _rigid_motion(centre, mesh.azimuth_rad, *_unit("rotation", k)) for k in range(3)]
        assert per_rad[0] == pytest.approx(expected[0], abs=0.05e-3)
        assert abs(per_rad[1]) == pytest.approx(expected[1], abs=0.05e-3)
        assert per_rad[2] == pytest.approx(0.0, abs=1e-15)
    assert math.hypot(*[mesh_vector(paper) @ _rigid_motion(centre, paper.azimuth_rad, *_unit("rotation", k))
                        for k in range(2)]) == pytest.approx(11.3e-3, abs=0.05e-3)


# --- assembled level: the whole rig moving rigidly ------------------------------------------------------------

def _shaft_axial_offsets(model):
    """z offset of each shaft's node 0 that puts every pair of meshing gears in one plane."""
    cfg = model.config
    z = {cfg.drive.shaft: 0.0}
    for _ in cfg.meshes:
        for m in cfg.meshes:
            a, b = cfg.gear(m.gear_a), cfg.gear(m.gear_b)
            za, zb = cfg.shaft(a.shaft).node_z_m()[a.node], cfg.shaft(b.shaft).node_z_m()[b.node]
            if a.shaft in z and b.shaft not in z:
                z[b.shaft] = z[a.shaft] + za - zb
            elif b.shaft in z and a.shaft not in z:
                z[a.shaft] = z[b.shaft] + zb - za
    return z


def _whole_rig_motion(model, translation, rotation, pivot=PIVOT_M):
    q = np.zeros(model.n_dof)
    offsets = _shaft_axial_offsets(model)
    for shaft in model.config.shafts:
        x, y = model.train.position_m[shaft.name]
        for node, z in enumerate(shaft.node_z_m()):
            d = model.dofs.node_dofs(shaft.name, node)
            q[d[:3]] = translation + np.cross(rotation, np.array([x, y, z + offsets[shaft.name]]) - pivot)
            q[d[3:]] = rotation
    return q


def _default_rig(element=None, bearings=True):
    """The default rig, its meshes set to `element` (None: as in the file, i.e. the default element)."""
    def mutate(d):
        for m in d["meshes"]:
            if element is not None:
                m["element"] = element
        if not bearings:
            del d["bearings"]
            d["damping"] = {"alpha_per_s": 0.0}
    return assemble(config_from_dict(mutated(mutate)))


@pytest.mark.parametrize("element", ELEMENTS)
def test_whole_rig_rigid_motion_strains_no_mesh_only_with_the_consistent_element(element):
    """The unsupported default rig (no bearings) moved as one rigid body: with the consistent element K q = 0 for
    all six motions; with the paper element the two helical meshes are strained by the tilts about x and y."""
    model = _default_rig(element, bearings=False)
    scale = np.linalg.norm(model.K, 2)
    for kind, axis in MOTIONS:
        q = _whole_rig_motion(model, *_unit(kind, axis, 1e-3))
        p = model.mesh_vectors @ q
        strained = element == "paper" and kind == "rotation" and axis < 2
        if strained:
            assert np.all(np.abs(p) > 1e-3 * 1e-3), (kind, axis, p)   # ~ 11 mm/rad x 1 mrad
        else:
            assert np.all(np.abs(p) < 1e-12 * (np.abs(model.mesh_vectors) @ np.abs(q))), (kind, axis, p)
            assert np.linalg.norm(model.K @ q) < 1e-10 * scale * np.linalg.norm(q)


@pytest.mark.parametrize("kind,axis", MOTIONS, ids=[f"{k}-{'xyz'[a]}" for k, a in MOTIONS])
def test_default_rig_moved_rigidly_strains_no_mesh(kind, axis):
    """The rig file as shipped (no element key), without bearings, moved as one rigid body: no mesh deflects."""
    model = _default_rig(bearings=False)
    q = _whole_rig_motion(model, *_unit(kind, axis, 1e-3))
    assert np.all(np.abs(model.mesh_vectors @ q) <= 1e-12 * (np.abs(model.mesh_vectors) @ np.abs(q)))


def test_mesh_element_key_selects_the_element_and_defaults_to_consistent():
    default = assemble(load_config(DEFAULT_RIG))
    assert {m.element for m in default.train.meshes} == {"consistent"}
    paper = _default_rig("paper")
    for k, mesh in enumerate(paper.train.meshes):
        assert mesh.element == "paper"
        idx = np.concatenate([paper.gear_dofs(mesh.driving_gear), paper.gear_dofs(mesh.driven_gear)])
        np.testing.assert_array_equal(paper.mesh_vectors[k, idx],
                                      line_of_action(mesh.helix_rad, mesh.psi_rad, mesh.sign,
                                                     mesh.base_radius_driving_m, mesh.base_radius_driven_m))
    np.testing.assert_array_equal(default.mesh_vectors, _default_rig("consistent").mesh_vectors)


@pytest.mark.parametrize("gear_node", [2, 1])
@pytest.mark.parametrize("element", ELEMENTS)
def test_the_hand_matters_only_off_mid_span_and_only_to_the_consistent_element(gear_node, element):
    """Flipping both hands (same rotation) mirrors the pair in z. On an axially symmetric pair (gears at mid-span,
    equal bearings) that is an exact symmetry: identical spectra for either element. With the gears off mid-span
    the axial thrust's overturning moment about the pitch point couples with the separating force differently
    for the two hands, which the consistent element sees; the seed's element has an extra mirror symmetry (its
    lever arms at the tangent points) and cannot see it."""
    spectra = []
    for hands in (("left", "right"), ("right", "left")):
        d = gear_pair_dict(helix_deg=15.0)
        for g, hand in zip(d["gears"], hands, strict=True):
            g["node"], g["hand"] = gear_node, hand
        for b in d["bearings"]:
            b["kzz_n_per_m"] = 1e8
        d["meshes"][0]["element"] = element
        spectra.append(modal_analysis(assemble(config_from_dict(d)), 0.0, 8, "full").frequencies_hz)
    gap = np.max(np.abs(spectra[0] - spectra[1]))
    if gear_node == 1 and element == "consistent":
        assert gap > 10.0
    else:
        assert gap < 1e-6 * np.max(spectra[0])


@pytest.mark.parametrize("element", ELEMENTS)
def test_static_axial_thrust_is_the_textbook_ft_tan_beta(element):
    """Issue 20 item 4. A load torque T on the default rig's output (the input shaft held at its drive node) loads
    each mesh; the axial thrust on each driven gear equals the textbook F_t tan(beta) = (T_gear / r_p) tan(beta)
    = (T_gear / r_b) tan(beta_b) (the flank normal of an involute helicoid is inclined at beta_b) for the default
    element: 396.5 N on gear2 at 200 N m. The seed's `paper` element (eq. 17 with beta) gives (T_gear / r_b) tan(beta),
    1 / cos(alpha_t) = 7.2 % more (425 N). The mesh forces equal `mean_mesh_forces_n`, the frequency domain's F0."""
    from gear_rig.model.excitation import load_shaft, mean_mesh_forces_n
    d = mutated(lambda d: [m.update(element=element) for m in d["meshes"]])
    model = assemble(config_from_dict(d))
    torque = 200.0
    ratio = model.train.speed_ratio
    out = load_shaft(model)
    free = np.setdiff1d(np.arange(model.n_dof), [model.dofs.index(model.config.drive.shaft, 0, "theta_z")])
    f = np.zeros(model.n_dof)
    body = next(g for g in model.config.gears if g.shaft == out)
    f[model.gear_dofs(body.name)[5]] = -math.copysign(torque, ratio[out])     # the load resists the rotation
    x = np.zeros(model.n_dof)
    x[free] = np.linalg.solve(model.K[np.ix_(free, free)], f[free])
    forces = [m.stiffness_n_per_m * model.mesh_vectors[k] @ x for k, m in enumerate(model.train.meshes)]
    np.testing.assert_allclose(forces, mean_mesh_forces_n(model, torque), rtol=1e-7)
    thrusts = []
    for k, m in enumerate(model.train.meshes):
        gear = model.config.gear(m.driven_gear)
        carried = torque * abs(ratio[out] / ratio[gear.shaft])          # lossless: T_s |Omega_s| = T |Omega_out|
        axial = abs(model.mesh_vectors[k, model.gear_dofs(gear.name)[2]] * forces[k])
        beta, alpha_t = gear.helix_angle_rad, gear.transverse_pressure_angle_rad
        textbook = carried / gear.pitch_radius_m * math.tan(beta)
        assert carried / gear.base_radius_m * math.tan(m.base_helix_rad) == pytest.approx(textbook, rel=1e-12)
        expected = textbook if element == "consistent" else textbook / math.cos(alpha_t)
        assert axial == pytest.approx(expected, rel=1e-7), (m.name, axial, textbook)
        thrusts.append(axial)
    assert thrusts[0] == pytest.approx(396.5 if element == "consistent" else 425.0, abs=0.5)
