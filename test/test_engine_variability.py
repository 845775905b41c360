"""What a unit of the built-in CM gearbox (config/cm_rig.yaml) shows in the engine (docs/variability.md): run seeds
vary it by the stated amount, instances carry their 1x and probe runout, misalignment adds its 2x, starts are
steady, a hunting-tooth fault stays in its own shaft's TSA, a tooth fault lands on its tooth. Short runs at 10 kHz."""

import math

import numpy as np
import pytest

from gear_rig.cm import angular_resample, difference_signal, fm4, kurtosis, tacho_pulse_times, tsa
from gear_rig.engine import Engine, EngineSettings, Faults
from gear_rig.model.assembly import assemble
from gear_rig.model.config_load import load_config, parse_config
from gear_rig.model.geartrain import tooth_mesh_angles_rad

from rigs import REPO_ROOT

FS = 10_000.0
RPM = 2 * math.pi / 60
CM_RIG = REPO_ROOT / "config" / "cm_rig.yaml"


@pytest.fixture(scope="module")
def cm():
    return assemble(load_config(CM_RIG))


@pytest.fixture(scope="module")
def paper():
    return assemble(load_config(REPO_ROOT / "config" / "three_shaft_rig.yaml"))


def run(model, seconds, rpm, torque, instance=0, seed=0, faults=None, **kw):
    e = Engine(model, EngineSettings(sample_rate_hz=FS, initial_speed_rad_s=rpm * RPM, initial_torque_n_m=torque,
                                     instance_seed=instance, **kw), seed=seed)
    e.output_thread = False
    if faults:
        e.set_faults(Faults.from_dict(faults))
    data = e.step(int(round(FS * seconds))).data.copy()
    return {c.name: data[:, i] for i, c in enumerate(e.channels)}


def revolutions(rec, channel, ratio=1.0, spr=512):
    pulses = tacho_pulse_times(rec["tacho"], FS)
    return angular_resample(rec[channel], FS, pulses, ratio=ratio, samples_per_rev=spr).revolutions()


def line_velocity_mm_s(x, f, skip=0.25):
    n0 = int(len(x) * skip)
    t = np.arange(n0, len(x)) / FS
    return 2 * abs(np.mean(x[n0:] * np.exp(-2j * np.pi * f * t))) / (2 * np.pi * f) / math.sqrt(2) * 1e3


def test_runs_of_one_unit_differ_by_their_day(cm):
    """Run seeds 0..5 of instance 0 at 3000 rpm, 200 N m: the 8-revolution TSA's RMS spreads by 2-10 % (issue 21), the
    mesh force and the speed differ; the same seed repeats bit for bit."""
    rms, forces, speeds = [], [], []
    for seed in range(6):
        rec = run(cm, 0.3, 3000, 200, seed=seed)
        rms.append(np.std(tsa(revolutions(rec, "acc_b1a.x")[5:13].ravel(), 512)))
        forces.append(rec["mesh12.force"])
        speeds.append(rec["shaft1.speed"])
    cv = np.std(rms, ddof=1) / np.mean(rms)
    assert 0.02 <= cv <= 0.10, cv
    assert not any(np.array_equal(forces[0], f) for f in forces[1:])
    assert not any(np.array_equal(speeds[0], s) for s in speeds[1:])
    again = run(cm, 0.3, 3000, 200, seed=0)
    assert np.array_equal(again["mesh12.force"], forces[0])


def test_without_variability_a_unit_is_its_rig_file_exactly(cm):
    text = CM_RIG.read_text(encoding="utf-8")
    bare = assemble(parse_config(text[:text.index("\nvariability:")] + text[text.index("\ndamping:\n"):]))
    a = run(cm, 0.05, 1500, 200, seed=3, variability=False)
    b = run(bare, 0.05, 1500, 200, seed=3)
    assert all(np.array_equal(a[k], b[k]) for k in a)
    c = run(cm, 0.05, 1500, 200, seed=3)
    assert not np.array_equal(a["mesh12.force"], c["mesh12.force"])


def test_a_healthy_unit_shows_its_1x_on_the_housing_and_um_probe_orbits(cm):
    """0.3-3 mm/s of 1x (the largest housing accelerometer direction) at 3000 rpm, probe orbits of micrometres."""
    for instance in range(4):
        rec = run(cm, 0.6, 3000, 200, instance=instance)
        one_x = max(line_velocity_mm_s(rec[f"acc_{b.name}.{d}"], 50.0) for b in cm.config.bearings for d in "xy")
        assert 0.3 <= one_x <= 3.0, (instance, one_x)
        n0 = len(rec["time"]) // 4
        for b in cm.config.bearings:
            for d in "xy":
                ptp = np.ptp(rec[f"prox_{b.name}.{d}"][n0:])
                assert 1e-6 <= ptp <= 12e-6, (instance, b.name, d, ptp)
    # the paper's rig (no runout, stiff bearings) has nm-level orbits: the um come from the runout
    bare = run(cm, 0.3, 3000, 200, variability=False)
    assert np.ptp(bare["prox_b1a.x"][len(bare["time"]) // 4:]) < 0.2e-6


def test_coupling_misalignment_adds_a_2x_that_grows_with_offset_and_torque(cm):
    def two_x(par, torque):
        f = None if par is None else {"coupling_misalignment": [{"parallel_mm": par}]}
        rec = run(cm, 0.5, 3000, torque, faults=f)
        return max(line_velocity_mm_s(rec[f"acc_b1a.{d}"], 100.0) for d in "xy")
    healthy, small, large = two_x(None, 800), two_x(0.2, 800), two_x(0.6, 800)
    assert healthy < small < large
    assert large > 3 * healthy
    assert two_x(0.6, 200) < 0.6 * large
    with pytest.raises(Exception, match="parallel_mm or angular_mrad"):
        Faults.from_dict({"coupling_misalignment": [{"parallel_mm": 0.0}]})


def test_an_untrimmed_healthy_record_has_its_steady_kurtosis(cm):
    rec = run(cm, 0.6, 3000, 200)
    transient = run(cm, 0.6, 3000, 200, start_at_equilibrium=False)
    n0 = int(0.2 * FS)
    for ch in ("acc_b1a.x", "acc_b2a.y", "acc_b3b.x"):
        steady = kurtosis(rec[ch][n0:])
        assert abs(kurtosis(rec[ch]) - steady) < 0.05 * steady, ch
        ms = int(FS / 1000)
        assert np.abs(rec[ch][:ms]).max() < 1.2 * np.abs(rec[ch][n0:]).max()
    # asked for, the start transient is there
    assert np.abs(transient["acc_b1a.x"][:5 * int(FS / 1000)]).max() > 2 * np.abs(rec["acc_b1a.x"][n0:]).max()


SPALL = {"tooth_defects": [{"gear": "gear1", "tooth": 3, "kind": "spall", "size_mm": 3.0}]}


def _fm4s(model, faults):
    rec = run(model, 1.6, 1500, 800, faults=faults)
    r2 = abs(model.train.speed_ratio["shaft2"])
    teeth = {g.name: g.teeth for g in model.config.gears}
    a1 = tsa(revolutions(rec, "acc_b1a.x").ravel(), 512)
    a2 = tsa(revolutions(rec, "acc_b1a.x", r2).ravel(), 512)
    return fm4(a1, [teeth["gear1"]]), fm4(a2, [teeth["gear2"], teeth["gear3"]])


def test_with_hunting_teeth_a_gears_fault_stays_in_its_own_shafts_tsa(cm, paper):
    """A 3 mm spall (FM4 on this helical rig rises with pits of about 3 mm at working load: docs/cm.md) on gear1:
    with hunting teeth its shaft's TSA shows it (FM4 2.3 x healthy) and shaft2's does not (0.97 x); on the paper's
    rig, whose 23:46 pair repeats every two turns of gear1, shaft2's TSA takes it up (1.2 x)."""
    own0, other0 = _fm4s(cm, None)
    own1, other1 = _fm4s(cm, SPALL)
    assert own1 > 2 * own0
    assert other1 < 1.1 * other0
    p_own0, p_other0 = _fm4s(paper, None)
    p_own1, p_other1 = _fm4s(paper, SPALL)
    assert p_other1 > 1.1 * p_other0


@pytest.mark.parametrize("gear, teeth", [("gear1", (3, 14)), ("gear2", (5, 30))])
def test_a_tooth_fault_lands_on_its_tooth_in_the_tsa(cm, gear, teeth):
    """The TSA of the gear's shaft peaks where tooth k is at the pitch point (gear_rig.model.geartrain
    .tooth_mesh_angles_rad); revolution 0 of the TSA starts at the first detected tacho pulse, one input turn in."""
    cfg = cm.config
    shaft = cfg.gear(gear).shaft
    ratio = cm.train.speed_ratio[shaft]
    orders = [g.teeth for g in cfg.gears if g.shaft == shaft]
    spr = 1024
    found = []
    for tooth in teeth:
        f = {"tooth_defects": [{"gear": gear, "tooth": tooth, "kind": "spall", "size_mm": 2.0}]}
        rec = run(cm, 1.2, 1500, 800, faults=f)
        d = difference_signal(tsa(revolutions(rec, "acc_b1a.x", abs(ratio), spr).ravel(), spr), orders)
        energy = np.convolve(np.r_[d, d] ** 2, np.ones(16) / 16, mode="same")[spr // 2:spr // 2 + spr]
        peak = ((np.argmax(energy) + spr // 2) % spr) / spr
        angle = tooth_mesh_angles_rad(cfg, cm.train, gear, tooth)["mesh12"] / (2 * math.pi)
        start = ratio * 1.0            # the shaft's angle (rev) at the first detected pulse
        predicted = ((angle - start) if ratio > 0 else (start - angle)) % 1.0
        found.append((peak, predicted))
    pitch = 1.0 / cfg.gear(gear).teeth
    for peak, predicted in found:       # the impact and its path's delay sit within a tooth pitch of the mesh
        assert abs((peak - predicted + 0.5) % 1.0 - 0.5) < pitch, (peak, predicted)
    (p1, q1), (p2, q2) = found          # and two teeth are as far apart as their numbers say
    assert abs(((p2 - p1) - (q2 - q1) + 0.5) % 1.0 - 0.5) < 0.2 * pitch


def test_a_units_day_does_not_depend_on_how_the_run_is_cut_into_blocks(cm):
    """The day's conditions act at fixed sample indices (mesh conditions every 50 ms, the set points per sample), so
    a run cut into odd blocks gives the samples of one long step, to rounding."""
    def samples(blocks):
        e = Engine(cm, EngineSettings(sample_rate_hz=FS, initial_speed_rad_s=2000 * RPM, initial_torque_n_m=300.0,
                                      instance_seed=4), seed=9)
        e.output_thread = False
        return np.vstack([e.step(n).data.copy() for n in blocks])
    one = samples([3000])
    cut = samples([37, 463, 1500, 1, 999])
    scale = np.max(np.abs(one), axis=0) + 1e-300
    assert np.max(np.abs(one - cut) / scale) < 1e-9


def test_the_oil_warms_the_meshes_conditions_over_a_long_run(cm):
    from gear_rig.engine.mesh.conditions import MeshConditions
    from gear_rig.model.variability import draw_run
    v = cm.config.variability
    run_ = draw_run(v, 0)
    mc = MeshConditions(cm, [0, 1], v.oil, run_, FS)
    assert mc.next_update(0) == mc.interval == round(0.05 * FS) and mc.due(0) and not mc.due(1)
    (s0, d0, b0), (s1, d1, b1) = mc.at(0), mc.at(int(3600 * FS))
    assert run_.oil_temperature_c(3600.0) > run_.oil_temperature_c(0.0) + 5     # an hour's warm-up
    assert np.all(d1 < d0) and np.all(s1 < s0) and np.all(b1 < b0)           # thinner oil, softer steel, less play
    assert all(np.array_equal(x, y) for x, y in zip(mc.at(mc.interval - 1), mc.at(0), strict=True))   # held
