"""Sliding friction at the mesh (gear_rig/model/gears/friction.py, gear_rig/engine/mesh/friction.py): on a spur pair
it reverses exactly at the pitch point with the lever arm rho_1; on a helical pair the slices spread the reversal;
the loads it puts on the gears are internal (no net force or moment on the pair); in the engine it excites the gears
across the line of action and changes from run to run, and block cuts do not change it."""

import math

import numpy as np
import pytest

from gear_rig.engine import Engine, EngineSettings
from gear_rig.engine.mesh.friction import MU_RANGE, friction_columns
from gear_rig.model.assembly import assemble
from gear_rig.model.config_load import load_config
from gear_rig.model.gears.friction import friction_shape
from gear_rig.model.gears.geometry import PairGeometry
from gear_rig.model.gears.pair import pitch_point_s

from rigs import DEFAULT_RIG

A20 = math.radians(20.0)
SPUR = PairGeometry(20, 40, 0.003, A20, 0.0, 0.020)
HELICAL = PairGeometry(23, 46, 0.0025, A20, math.radians(20.0), 0.020)
FS = 20_000.0


@pytest.fixture(scope="module")
def model():
    return assemble(load_config(DEFAULT_RIG))


def test_spur_friction_reverses_at_the_pitch_point_with_the_roll_length_as_its_arm():
    eps = SPUR.transverse_contact_ratio
    shape = friction_shape(SPUR, 256)
    theta = shape.phase
    single = (theta > eps - 1 + 0.01) & (theta < 0.99)          # one pair in contact, at s = theta
    s = theta[single]
    sp = pitch_point_s(SPUR)
    expect = np.sign(s - sp)
    assert np.array_equal(np.sign(shape.sliding[single][np.abs(s - sp) > 0.01]), expect[np.abs(s - sp) > 0.01])
    assert np.allclose(np.abs(shape.sliding[single][np.abs(s - sp) > 0.01]), 1.0, atol=1e-12)
    assert np.allclose(shape.arm_m[single], expect * SPUR.roll_length_m(1, s), rtol=1e-9, atol=1e-12)
    assert shape.line_of_action_m == pytest.approx(SPUR.roll_length_m(1, 0.3) + SPUR.roll_length_m(2, 0.3))


def test_helical_slices_spread_the_reversal_over_the_face():
    spur_like = friction_shape(SPUR, 128)
    helical = friction_shape(HELICAL, 128)
    assert np.ptp(spur_like.sliding) > 1.9                       # from -1 to +1
    assert np.ptp(helical.sliding) < 0.5 * np.ptp(spur_like.sliding)
    assert np.all(np.abs(helical.sliding) < 1.0)


def test_friction_loads_are_internal_to_the_pair(model):
    """Each column puts a force pair on the gear centres and torques: with the forces moved back to the contact,
    nothing is left: net force zero, and net moment about gear 1's centre zero."""
    for k, mesh in enumerate(model.train.meshes):
        d1, d2 = model.gear_dofs(mesh.driving_gear), model.gear_dofs(mesh.driven_gear)
        gi = model.config.gear(mesh.driving_gear)
        gj = model.config.gear(mesh.driven_gear)
        centre = (gi.pitch_radius_m + gj.pitch_radius_m) * np.array([math.cos(mesh.azimuth_rad),
                                                                      math.sin(mesh.azimuth_rad)])
        for col in friction_columns(model, k):
            f1, f2 = col[d1[:2]], col[d2[:2]]
            assert np.allclose(f1 + f2, 0.0, atol=1e-15)
            moment = col[d1[5]] + col[d2[5]] + (centre[0] * f2[1] - centre[1] * f2[0])
            assert moment == pytest.approx(0.0, abs=1e-12 + 1e-9 * np.abs(col).max())


def _run(model, seconds, seed=0, **kw):
    eng = Engine(model, EngineSettings(sample_rate_hz=FS, initial_speed_rad_s=3000 * math.pi / 30,
                                       initial_torque_n_m=800.0, bearing_emission=False, **kw), seed=seed)
    eng.step(int(0.1 * FS))
    blk = eng.step(int(seconds * FS))
    return {c.name: blk.data[:, i].copy() for i, c in enumerate(blk.channels)}, eng


def test_friction_moves_the_gears_across_the_line_of_action_and_varies_with_the_day(model):
    """mesh12's line of action is mostly along y (pressure angle 21 deg from it): without friction gear1 hardly moves
    along x at the mesh frequency, with it several times more; two run seeds give two friction coefficients in
    MU_RANGE and different mesh forces."""
    def gmf_line(x):
        f = np.fft.rfftfreq(x.size, 1 / FS)
        a = np.abs(np.fft.rfft((x - x.mean()) * np.hanning(x.size)))
        return a[np.argmin(np.abs(f - 23 * 50.0))]

    dry, _ = _run(model, 0.4, mesh_friction=False)
    wet, eng = _run(model, 0.4)
    assert gmf_line(wet["gear1.x"]) > 3 * gmf_line(dry["gear1.x"])
    other, eng2 = _run(model, 0.4, seed=1)
    assert all(MU_RANGE[0] <= m <= MU_RANGE[1] for m in (*eng.friction.mu_run, *eng2.friction.mu_run))
    assert not np.allclose(eng.friction.mu_run, eng2.friction.mu_run)
    assert np.std(wet["mesh12.force"] - other["mesh12.force"]) > 0.01 * np.std(wet["mesh12.force"])


def test_friction_signals_do_not_depend_on_the_block_cut(model):
    a, _ = _run(model, 0.25)
    eng = Engine(model, EngineSettings(sample_rate_hz=FS, initial_speed_rad_s=3000 * math.pi / 30,
                                       initial_torque_n_m=800.0, bearing_emission=False), seed=0)
    parts = [eng.step(n).data.copy() for n in (int(0.1 * FS), 777, 1, int(0.25 * FS) - 778)]
    b = np.vstack(parts)[int(0.1 * FS):]
    names = [c.name for c in eng.channels]
    assert np.allclose(b[:, names.index("mesh12.force")], a["mesh12.force"], rtol=0, atol=1e-9)
