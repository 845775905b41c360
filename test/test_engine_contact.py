"""The gear-mesh contact in the engine: its limits (the linear mesh), its mean stiffness (the modal one), the contact
law (compressive only, separation), the implicit solve (independent of the sample rate) and the tables' layout."""

import copy
import math

import numpy as np
import pytest

from gear_rig.engine import Engine, EngineSettings
from gear_rig.engine.mesh.tables import build_mesh_tables
from gear_rig.model.assembly import assemble

from rigs import config_from_dict, default_dict

RPM = 2 * math.pi / 60


def _model(mesh_model="contact", **mesh_keys):
    d = copy.deepcopy(default_dict())
    for m in d["meshes"]:
        m["mesh_model"] = mesh_model
        m.update(mesh_keys)
    return assemble(config_from_dict(d))


def _run(model, n, fs=20_000.0, rpm=3000.0, torque=100.0, steps=(), **settings):
    eng = Engine(model, EngineSettings(sample_rate_hz=fs, initial_speed_rad_s=rpm * RPM, initial_torque_n_m=torque,
                                       sensors=(), **settings), seed=0)
    out, k = [], 0
    for at, action in [*steps, (n, None)]:
        out.append(eng.step(at - k).data.copy())
        k = at
        if action is not None:
            action(eng)
    return np.vstack(out), eng


def _channel(eng, data, name):
    return data[:, [c.name for c in eng.channels].index(name)]


@pytest.mark.parametrize("tooth_stiffness", ["potential_energy", "constant"])
def test_switched_off_contact_meshes_are_the_linear_mesh(tooth_stiffness):
    """With the stiffness fluctuation, the tooth errors and the contact loss switched off, a contact mesh is the
    seed's linear mesh: the same samples to rounding, through a speed and a torque step."""
    contact = _model("contact", tooth_stiffness=tooth_stiffness)
    linear = _model("linear")
    steps = [(1500, lambda e: e.set_speed_command(3300 * RPM)), (3000, lambda e: e.set_torque_command(300.0))]
    a, ea = _run(contact, 5000, steps=steps, mesh_fluctuation=False, tooth_errors=False, contact_loss=False)
    b, _ = _run(linear, 5000, steps=steps)
    assert ea.contact.n_meshes == 2
    scale = np.max(np.abs(b), axis=0) + 1e-300
    assert np.max(np.abs(a - b) / scale) < 1e-9


def test_contact_meshes_under_load_without_errors_never_separate_and_match_the_linear_mesh():
    """Constant stiffness, contact loss on, a load that keeps the teeth pressed: the contact law never acts."""
    a, ea = _run(_model("contact", tooth_stiffness="constant"), 4000, torque=300.0)
    b, _ = _run(_model("linear"), 4000, torque=300.0)
    assert ea.contact_stats[2] == 0
    scale = np.max(np.abs(b), axis=0) + 1e-300
    assert np.max(np.abs(a - b) / scale) < 1e-9


def test_mean_time_varying_stiffness_is_the_modal_mesh_stiffness():
    model = _model("contact")
    settings = EngineSettings(sample_rate_hz=20_000.0)
    for t in build_mesh_tables(model, settings):
        k_modal = model.train.meshes[t.mesh].stiffness_n_per_m
        assert t.mean_stiffness_n_per_m(points=512) == pytest.approx(k_modal, rel=1e-9)
        # the healthy table really fluctuates over a mesh cycle (a helical pair: mildly)
        k = t.pair_values(np.linspace(0, 1, 400, endpoint=False))[0].sum(axis=1)
        assert 0.005 < np.ptp(k) / k_modal < 0.5


def test_geometry_derived_mesh_stiffness_is_the_potential_energy_mean():
    """`stiffness_n_per_m: geometry`: the modal mesh stiffness is the tooth model's own mean (model units)."""
    from gear_rig.model.gears.pair import model_units, pair_of
    from gear_rig.model.gears.stiffness import mean_mesh_stiffness_n_per_m
    model = _model("contact", stiffness_n_per_m="geometry")
    for m in model.train.meshes:
        pair = pair_of(model.config, m.driving_gear, m.driven_gear)
        assert m.stiffness_n_per_m == pytest.approx(model_units(pair)[0] * mean_mesh_stiffness_n_per_m(pair),
                                                    rel=1e-9)
    assert 3e8 < model.train.meshes[0].stiffness_n_per_m < 6e8


def test_torque_drop_to_near_zero_separates_the_teeth_and_the_force_stays_compressive():
    """A load step 200 -> 2 N m: with the tooth errors' transmission error the lightly loaded teeth lose contact
    part of the time; the tooth force is never tensile (the backlash is wide enough that no back flank touches)."""
    model = _model("contact", backlash_m=5e-3)
    data, eng = _run(model, 12_000, torque=200.0, steps=[(4000, lambda e: e.set_torque_command(2.0))])
    for mesh in ("mesh12", "mesh34"):
        force = _channel(eng, data, f"{mesh}.force")
        assert force.min() >= 0.0
        before, after = force[1000:4000], force[6000:]
        assert np.mean(before == 0.0) == 0.0
        assert np.mean(after == 0.0) > 0.01, mesh
    assert eng.contact_stats[1] == 0


def _rattle_fraction(fs):
    """Share of mesh-samples out of contact, lightly loaded with a 5 um TE, its mesh12 order near mode 1."""
    model = _model("contact", tooth_stiffness="constant",
                   transmission_error=[{"order": 1, "amplitude_m": 5e-6, "phase_deg": 0.0}])
    eng = Engine(model, EngineSettings(sample_rate_hz=fs, initial_speed_rad_s=2100 * RPM, initial_torque_n_m=5.0,
                                       sensors=()))
    eng.step(int(0.2 * fs))
    s0 = eng.contact_stats.copy()
    n = int(0.5 * fs)
    eng.step(n)
    ds = eng.contact_stats - s0
    assert ds[1] == 0
    return ds[2] / (2 * n)


def test_implicit_contact_solve_does_not_depend_on_the_sample_rate():
    """The compression is solved with the hold's feedthrough at each sample, so the out-of-contact share of a
    rattling mesh converges with the sample rate (an explicit one-sample-lag feedback moved it by 8 points)."""
    f = {fs: _rattle_fraction(fs) for fs in (20_000.0, 50_000.0, 100_000.0)}
    assert 0.3 < f[50_000.0] < 0.95
    assert abs(f[20_000.0] - f[100_000.0]) < 0.025, f
    assert abs(f[50_000.0] - f[100_000.0]) < 0.012, f


def test_pair_tables_follow_the_tooth_indices_over_the_hunting_period():
    """Pair n has driving tooth -n mod z1 (the driving gear turns counter-clockwise here) and its driven tooth
    advances with n; each pair of teeth meets once per hunting period lcm(z1, z2)."""
    model = _model("contact")
    for t in build_mesh_tables(model, EngineSettings(sample_rate_hz=20_000.0)):
        mesh = model.train.meshes[t.mesh]
        z1 = model.config.gear(mesh.driving_gear).teeth
        z2 = model.config.gear(mesh.driven_gear).teeth
        assert t.period == math.lcm(z1, z2)
        assert len(set(zip(t.t1map.tolist(), t.t2map.tolist(), strict=True))) == t.period
        steps = np.diff(t.t1map) % z1
        assert np.all((steps == 1) | (steps == z1 - 1))
        assert np.all(np.diff(t.t2map) % z2 == np.diff(t.t2map)[0] % z2)


def test_contact_mesh_steady_state_matches_the_frequency_domain_loaded_te():
    """Time domain against frequency domain for the time-varying stiffness: the engine's contact meshes (ideal
    teeth, always in contact) at 3000 rpm and 200 N m, and `forced_response` of the same rig, whose contact meshes
    carry the linearised loaded transmission error -(F0/k) sum A_n cos(n phi + psi_n) of the same stiffness
    series: every strong mesh-force line (above 15 % of the largest) agrees within 3 % (100 kHz keeps the hold's
    amplitude error (w dt)^2 / 12 below 0.2 %). The frequency domain is first order in the fluctuation: weaker lines
    also carry the second-order products of strong ones (mesh12's 4x gets (k(t) - k) times its resonant 3x, ~30 %
    of that line), which only the time domain has."""
    from gear_rig.analysis.response import forced_response
    model = _model("contact")
    rpm, torque, fs = 3000.0, 200.0, 100_000.0
    data, eng = _run(model, int(0.5 * fs), fs=fs, rpm=rpm, torque=torque, tooth_errors=False, contact_loss=False,
                     mesh_friction=False, bearing_emission=False)     # the frequency domain has neither
    res = forced_response(model, [rpm * RPM], "te", "direct", load_torque_n_m=torque, rigid_body="prescribed")
    t = data[:, 0]
    for k, mesh in enumerate(model.train.meshes):
        f = _channel(eng, data, f"{mesh.name}.force")
        for h, w in enumerate(res.frequencies_rad_s[0]):
            expected = abs(res.mesh_force[0, h, k])
            if expected < 0.15 * np.abs(res.mesh_force[0, :, k]).max():
                continue
            cols = np.column_stack([np.cos(w * t), np.sin(w * t), np.ones_like(t)])
            c = np.linalg.lstsq(cols, f, rcond=None)[0]
            assert np.hypot(c[0], c[1]) == pytest.approx(expected, rel=0.03), (mesh.name, w)


def test_engines_sharing_a_model_give_what_engines_on_a_fresh_model_give():
    """The healthy pair tables and the error basis are cached per model and shared by its engines (fleet workers
    set up one engine per run on one model). An earlier engine with another gearbox instance and a cracked tooth
    must leave nothing in the shared tables that changes a later engine's samples, for either instance."""
    crack = {"tooth_defects": [{"gear": "gear1", "tooth": 3, "severity": 0.5}]}

    def run(model, seed, faults=None):
        steps = [(100, lambda e: e.set_faults(faults))] if faults else []
        return _run(model, 400, instance_seed=seed, steps=steps)[0]

    shared = _model()
    first = run(shared, 5, crack)
    second = run(shared, 2)
    assert np.array_equal(second, run(_model(), 2))
    assert np.array_equal(first, run(_model(), 5, crack))
    assert not np.allclose(first, second)         # the two instances differ, so the test can tell them apart


def test_a_fault_change_keeps_the_instances_tooth_errors_without_drawing_them_again(monkeypatch):
    """A tooth fault changes the stiffness tables only; the tooth-error tables of the engine's instance are kept
    (drawing them cost two thirds of a fault change on the loop thread) and equal a fresh build's."""
    import gear_rig.engine.mesh.tables as mesh_tables

    model = _model()
    eng = Engine(model, EngineSettings(sample_rate_hz=20_000.0, initial_speed_rad_s=300.0, initial_torque_n_m=100.0,
                                       instance_seed=4, sensors=()), seed=0)
    draws = []
    real = mesh_tables._gear_errors
    monkeypatch.setattr(mesh_tables, "_gear_errors", lambda *a: draws.append(a) or real(*a))
    eng.set_faults({"tooth_defects": [{"gear": "gear1", "tooth": 3, "severity": 0.5}]})
    assert draws == []
    fresh = build_mesh_tables(model, eng.settings, None)
    assert len(draws) > 0                          # the fresh build does draw (the counter works)
    for kept, new in zip(eng.contact.tables, fresh, strict=True):
        np.testing.assert_array_equal(kept.e1, new.e1)
        np.testing.assert_array_equal(kept.e2, new.e2)
        assert np.any(kept.e1) and np.any(kept.e2)
