"""Planetary stages in the time domain: the stage meshes' tables, the static load path at standstill, the centripetal
stiffness in the reduced model, load sharing under a planet position error, and reproducible runs."""

import math

import numpy as np
import pytest
import scipy.linalg
from planetary_rigs import EXAMPLE_RIG, engine_rig_dict

from gear_rig.engine import Engine, EngineSettings
from gear_rig.engine.base.types import SensorSpec
from gear_rig.engine.core.reduction import ReducedModel
from gear_rig.engine.mesh.contact import MeshContact
from gear_rig.engine.mesh.stage_tables import stage_meshes
from gear_rig.model.assembly import assemble
from gear_rig.model.config_load import load_config
from gear_rig.model.gears.stiffness import pair_tables
from gear_rig.model.planetary.geometry import stage_pairs
from gear_rig.model.planetary.loads import elastic_static, stage_mesh_forces

from rigs import config_from_dict

RPM = 2 * math.pi / 60


@pytest.fixture(scope="module")
def example():
    return assemble(load_config(EXAMPLE_RIG))


def _mean_forces(model, speed, torque, seconds=0.1, fs=10_000.0, **settings):
    eng = Engine(model, EngineSettings(sample_rate_hz=fs, initial_speed_rad_s=speed, initial_torque_n_m=torque,
                                       sensors=(), **settings), seed=0)
    names = [c.name for c in eng.channels]
    data = eng.step(int(seconds * fs)).data
    return np.array([data[:, names.index(f"{r.mesh.name}.force")].mean() for r in stage_meshes(model)])


def _static_forces(model, torque):
    red = ReducedModel(model, 8000.0, [])
    q = elastic_static(model, red.B[:, red.layout.slices["torque"].start])
    return stage_mesh_forces(model, q)[:, 0] * torque


def test_stage_tables_keep_the_mean_stiffness_and_the_teeth_of_the_phasing(example):
    """Each of the 2N stage meshes is a contact mesh whose tables average to its mean stiffness (the model's), whose
    pair n has the teeth `pair_teeth` names, and whose sun-planet pair is the parallel pair of the same gears with its
    kinematic driver first (the one-planet limit: a stage's sun-planet mesh is a parallel pair); each planet has its
    own tooth errors, the sun and the ring one set each."""
    contact = MeshContact(example, EngineSettings(), [s.name for s in example.config.shafts])
    stage = example.planetary[0]
    tables = {t.mesh: t for t in contact.tables}
    refs = stage_meshes(example)
    assert [r.index for r in refs] == list(range(1, 7)) and all(r.index in tables for r in refs)
    for ref in refs:
        t = tables[ref.index]
        ideal = dict(t.__dict__, e1=0 * t.e1, e2=0 * t.e2)
        assert type(t)(**ideal).mean_stiffness_n_per_m(points=64) == pytest.approx(ref.mesh.stiffness_n_per_m,
                                                                                   rel=2e-3)
        for n in (0, 1, 7, t.period - 1):
            assert (t.t1map[n], t.t2map[n]) == stage.pair_teeth(ref.local, n)
        assert t.period == math.lcm(stage.config.member(ref.mesh.kind).teeth, stage.config.planets.teeth)
    sun = tables[1]
    external = stage_pairs(stage.config)[0]
    driver_first = external if not stage.meshes[0].phase.planet_drives else None
    s = np.arange(sun.k_tables.shape[1]) / sun.points_per_pitch
    k = pair_tables(driver_first, s, bore_radius_2_m=stage.config.planets.bore_diameter_m / 2)[0]
    k[s >= sun.epsilon_gamma] = 0.0
    np.testing.assert_allclose(sun.k_tables[0] / sun.k_tables[0].max(), k / k.max(), rtol=1e-12, atol=1e-15)
    assert np.array_equal(tables[1].e1, tables[2].e1) and np.array_equal(tables[4].e1, tables[5].e1)
    assert not np.array_equal(tables[1].e2, tables[2].e2) and not np.array_equal(tables[1].e2, tables[4].e2)
    assert 1e-7 < np.abs(tables[1].e2).max() < 1e-4


def test_at_standstill_a_stage_carries_its_static_load_path(example):
    """A rigid carrier frame at zero speed is the stationary model: with constant mesh stiffness the engine's tooth
    forces equal the static solution K^+ f of the load torque (an independent solve), and the planets share the
    example's load within 3 % (its floating sun)."""
    forces = _mean_forces(example, 0.0, 5000.0, mesh_fluctuation=False, tooth_errors=False)
    static = _static_forces(example, 5000.0)
    np.testing.assert_allclose(forces, static, rtol=1e-8)
    sun = forces[:3]
    assert np.ptp(sun) / sun.mean() < 0.07 and sun.min() > 0


def test_the_centripetal_stiffness_is_scheduled_with_the_gyroscopics():
    """The reduced model's eigenvalues at a speed follow the full model's with Coriolis and centripetal terms
    (M, C + w G, K + w^2 Kc) to 1e-5 (measured 3e-7), and without Kc they would be 1e-2 off (at a carrier speed,
    125 Hz, that makes it count)."""
    model = assemble(config_from_dict(engine_rig_dict(30, 30)))
    red = ReducedModel(model, 6000.0, [])
    speed = 30000 * RPM
    s_red = np.linalg.eigvals(red.state_space(speed)[0])
    n = model.n_dof
    Minv = np.linalg.inv(model.M)

    def full(with_kc):
        K = model.stiffness_at(speed) if with_kc else model.K
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ (model.C + speed * model.G)]])
        return scipy.linalg.eigvals(A)

    low = np.sort(np.abs(s_red.imag[(s_red.imag > 2 * math.pi * 50) & (s_red.imag < 2 * math.pi * 1500)]))
    errors = []
    for with_kc in (True, False):
        ref = full(with_kc)
        ref = np.sort(ref.imag[ref.imag > 0])
        errors.append(max(np.min(np.abs(ref - w)) / w for w in low))
    assert errors[0] < 1e-5 and errors[1] > 1e-3, errors


def test_a_planet_position_error_shifts_the_load_between_the_planets():
    """A pin 5 um off tangentially (against the mesh forces: the planet is pushed into both its meshes) loads its
    planet's meshes by the linear static answer to that interference, within 3 % of the change, and the sun's torque
    stays shared out: the sum of the sun meshes' forces is unchanged. (The other sign unloads the planet; one that
    would lose both its contacts is a free body, which the engine does not resolve: docs/planetary.md.)"""
    model = assemble(config_from_dict(engine_rig_dict(30, 30)))
    healthy = _mean_forces(model, 100 * RPM, 300.0, seconds=0.3, tooth_errors=False)
    faults = {"planet_position_errors": [{"stage": "stage1", "planet": 1, "tangential_um": -5.0}]}
    eng = Engine(model, EngineSettings(sample_rate_hz=10_000.0, initial_speed_rad_s=100 * RPM,
                                       initial_torque_n_m=300.0, sensors=(), tooth_errors=False), seed=0)
    eng.set_faults(faults)
    names = [c.name for c in eng.channels]
    data = eng.step(3000).data
    shifted = np.array([data[:, names.index(f"{r.mesh.name}.force")].mean() for r in stage_meshes(model)])
    # the linear prediction: a separation e on planet 1's meshes, F = k (a . q - e), K q = f + k a e
    stage = model.planetary[0]
    psi = stage.planet_angles_rad[0]
    delta_vec = -5e-6 * np.array([-math.sin(psi), math.cos(psi), 0.0])
    f = np.zeros(model.n_dof)
    offsets = np.zeros(6)
    for j, m in enumerate(stage.meshes):
        if m.planet == 0:
            offsets[j] = -m.vector[stage.planet_dofs[0][:3]] @ delta_vec     # the separation the tables add
            f += m.stiffness_n_per_m * m.vector * offsets[j]
    q = elastic_static(model, f)[:, 0]
    change = np.array([m.stiffness_n_per_m * (m.vector @ q - offsets[j]) for j, m in enumerate(stage.meshes)])
    assert np.max(np.abs(change)) > 50.0        # the error matters at this load (~590 N a mesh)
    np.testing.assert_allclose(shifted - healthy, change, atol=0.03 * np.max(np.abs(change)))
    assert shifted[:3].sum() == pytest.approx(healthy[:3].sum(), rel=1e-3)


def test_a_planetary_run_repeats_bit_for_bit_and_does_not_depend_on_its_blocks(example):
    """Same rig, settings, seeds and commands: the same samples; cut into other blocks: the same to rounding. With a
    sun tooth fault and a planet-bearing defect switched on mid-run; the sun-planet force's strongest line is a
    harmonic of the stage's mesh frequency Z_s |f_s - f_c|."""
    fs, speed = 20_000.0, 1500 * RPM
    faults = {"tooth_defects": [{"gear": "stage1.sun", "tooth": 4, "kind": "chip", "size_mm": 1.0}],
              "bearing_defects": [{"bearing": "stage1.planet2", "kind": "inner", "size_mm": 0.5}]}

    def run(blocks):
        eng = Engine(example, EngineSettings(sample_rate_hz=fs, initial_speed_rad_s=speed, initial_torque_n_m=4000.0,
                                             instance_seed=2), seed=5)
        out = []
        for i, n in enumerate(blocks):
            if i == len(blocks) // 2:
                eng.set_faults(faults)
            out.append(eng.step(n).data.copy())
        return np.vstack(out), [c.name for c in eng.channels]

    a, names = run([500] * 8)
    b, _ = run([500] * 8)
    c, _ = run([1000, 1000, 37, 1963])
    assert np.array_equal(a, b)
    assert np.allclose(a, c, rtol=1e-9, atol=1e-12 * np.abs(a).max(axis=0))
    assert any(n.startswith("acc_ring_top.") for n in names)
    x = a[:, names.index("stage1.sun-planet1.force")]
    spec = np.abs(np.fft.rfft((x - x.mean()) * np.hanning(len(x))))
    peak = np.fft.rfftfreq(len(x), 1 / fs)[np.argmax(spec)]
    fm = example.planetary[0].mesh_frequency_hz(speed)
    assert min(abs(peak - h * fm) for h in (1, 2, 3)) <= fs / len(x)


def test_a_planetary_rig_takes_explicit_sensors_and_refuses_bad_stage_faults(example):
    from gear_rig.errors import ConfigError
    eng = Engine(example, EngineSettings(sample_rate_hz=10_000.0, sensors=(SensorSpec("r", "accelerometer",
                                                                                      "ring_top", "xyz"),)))
    assert [c.name for c in eng.channels if c.name.startswith("r.")] == ["r.x", "r.y", "r.z"]
    for bad, match in (({"tooth_defects": [{"gear": "stage1.planet4", "tooth": 1, "size_mm": 1.0, "kind": "chip"}]},
                        r"is not a gear; have \['pinion', 'wheel', 'stage1.sun'"),
                       ({"tooth_defects": [{"gear": "stage1.ring", "tooth": 99, "size_mm": 1.0, "kind": "chip"}]},
                        r"tooth must be < 99"),
                       ({"tooth_defects": [{"gear": "stage1.sun", "tooth": 1, "size_mm": 1.0, "kind": "chip",
                                            "flank": "ring"}]}, r"flank is for a planet's tooth"),
                       ({"planet_position_errors": [{"stage": "stage1", "planet": 4, "tangential_um": 5.0}]},
                        r"planet must be <= 3"),
                       ({"bearing_defects": [{"bearing": "stage1.planet9", "kind": "inner", "size_mm": 0.5}]},
                        r"is not a bearing")):
        with pytest.raises(ConfigError, match=match):
            eng.set_faults(bad)
