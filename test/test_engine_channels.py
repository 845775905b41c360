"""Outputs on demand (EngineSettings.channels): the engine computes only the channels asked for, and each kept channel
is the same bits as in a run of every channel, for every channel kind, through a ramp, a load step, tooth faults,
bearing defects and a bearing-stiffness fault (a new reduction), cut into odd blocks. Shared set-up (engines on one
model share reductions, systems and start states) gives the samples a cold process gives. The dataset runner, the
`simulate --channels` option and the node's `channels` parameter pass the names on."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from gear_rig.engine import Engine, EngineSettings
from gear_rig.errors import ConfigError
from gear_rig.model.assembly import assemble
from gear_rig.model.config_load import load_config

from rigs import DEFAULT_RIG, REPO_ROOT

MOTOR_RIG = REPO_ROOT / "config" / "motor_rig.yaml"
RPM = 2 * math.pi / 60
FS = 20_000.0
FAULTS = {"tooth_defects": [{"gear": "gear1", "tooth": 3, "kind": "crack", "depth_fraction": 0.4}],
          "bearing_defects": [{"bearing": "b1a", "kind": "outer", "size_mm": 0.5}]}


@pytest.fixture(scope="module")
def models():
    return {"default": assemble(load_config(DEFAULT_RIG)), "motor": assemble(load_config(MOTOR_RIG))}


def _run(model, channels=None, seed=5, **settings):
    """A run with every kind of event, in blocks of odd sizes (the same cut for every selection)."""
    eng = Engine(model, EngineSettings(sample_rate_hz=FS, initial_speed_rad_s=1500 * RPM, initial_torque_n_m=200.0,
                                       instance_seed=2, channels=channels, **settings), seed=seed)
    bearings = [b.name for b in model.config.bearings]
    out = []
    for n, action in ((1500, None), (777, "faults"), (2049, "ramp"), (1001, "load"), (1313, "wear"), (901, None)):
        if action == "faults":
            eng.set_faults(FAULTS)
        elif action == "ramp":
            eng.set_speed_command(2500 * RPM, ramp_s=0.1)
        elif action == "load":
            eng.set_torque_command(400.0, ramp_s=0.02)
        elif action == "wear":
            eng.set_faults(dict(FAULTS, bearing_stiffness_loss=[{"bearing": bearings[-1], "fraction": 0.3}]))
        out.append(eng.step(n).data.copy())
    return eng, np.vstack(out)


@pytest.fixture(scope="module")
def full(models):
    out = {}
    for rig, model in models.items():
        eng, data = _run(model)
        out[rig] = ([c.name for c in eng.channels], data)
    return out


KINDS = {   # channel kind -> a predicate on the name
    "kinematics": lambda n: n == "tacho" or n.startswith("shaft"),
    "gear displacement": lambda n: n.startswith("gear") and n.endswith((".x", ".y", ".z")),
    "mesh force": lambda n: n.endswith(".force"),
    "accelerometer": lambda n: n.startswith("acc_"),
    "probe": lambda n: n.startswith("prox_"),
    "encoder": lambda n: n.split(".")[0] in ("enc_motor", "tacho3"),        # config/motor_rig.yaml's encoders
    "drive torque": lambda n: n in ("motor.torque", "load.torque"),
}


@pytest.mark.parametrize("rig", ["default", "motor"])
@pytest.mark.parametrize("kind", list(KINDS))
def test_a_kept_channel_is_the_same_bits_as_in_a_full_run(models, full, rig, kind):
    """Each kind alone (one channel of it, and every channel of it) and together with one of every other kind."""
    names, data = full[rig]
    of_kind = [n for n in names[1:] if KINDS[kind](n)]
    if not of_kind:
        assert rig == "default" and kind in ("encoder", "drive torque")     # the default rig's ideal drive has none
        return
    others = [next(n for n in names[1:] if KINDS[k](n)) for k in KINDS if k != kind and any(map(KINDS[k], names))]
    for pick in ([of_kind[-1]], of_kind, [of_kind[0], *others]):
        eng, sub = _run(models[rig], channels=tuple(reversed(pick)))
        kept = [c.name for c in eng.channels]
        assert kept[0] == "time" and set(kept[1:]) == set(pick)
        assert kept == [n for n in names if n in kept]          # in the engine's order, whatever the order asked
        assert sub.shape == (len(data), len(kept))
        np.testing.assert_array_equal(sub, data[:, [names.index(n) for n in kept]])


def test_fewer_channels_compute_less(models):
    """What is not asked for is not computed: no sensor chain, no product groups, no encoder stepped."""
    eng, _ = _run(models["motor"], channels=("tacho",))
    assert eng.chain.n == 0 and len(eng._plan.rows) == 0
    assert eng.selection.encoders == () and eng._twist is None
    some = Engine(models["default"], EngineSettings(sample_rate_hz=FS, channels=("acc_b1a.x", "acc_b3b.z")))
    assert some.chain.n == 2 and len(some._plan.rows) == 2


def test_a_product_row_does_not_depend_on_the_rows_computed_with_it():
    """The compiled output product (gear_rig/engine/core/products.py) in every tile position and chunk length: a row
    alone, first or second of its tile, among many, is the same bits; and it is the dot product to rounding."""
    from gear_rig.engine.core.products import ProductPlan, run_products
    rng = np.random.default_rng(3)
    def product(X, C, rows):
        plan = ProductPlan(np.asarray(rows), np.arange(0), np.arange(0), 0)
        parts = {"C": np.zeros((plan.width, C.shape[1]))}
        parts["C"][:len(rows)] = C[rows]
        Y = np.empty((X.shape[0], plan.width))
        run_products(X, parts, Y)
        return Y[:, :len(rows)]

    for n in (1, 3, 4, 7, 512):
        X = rng.standard_normal((n, 173))
        C = rng.standard_normal((9, 173))
        every = product(X, C, list(range(9)))
        np.testing.assert_allclose(every, X @ C.T, rtol=1e-12, atol=1e-12 * np.abs(X @ C.T).max())
        for rows in ([4], [4, 0], [0, 4], [8, 4, 2], [4, 4]):
            np.testing.assert_array_equal(product(X, C, rows), every[:, rows])


@pytest.mark.parametrize("channels, match", [
    (("acc_b1a.q",), r"'acc_b1a.q' \(did you mean 'acc_b1a.[xyz]'\?\) is not a channel"),
    (("tacho", "tacho"), r"more than once"),
    ("tacho", r"list of channel names"),
    ((3,), r"list of channel names"),
])
def test_bad_channel_names_are_refused_in_one_line(models, channels, match):
    with pytest.raises(ConfigError, match=match):
        Engine(models["default"], EngineSettings(sample_rate_hz=FS, channels=channels))


SHARED = """
import math, sys, numpy as np
from gear_rig.engine import Engine, EngineSettings
from gear_rig.model.assembly import assemble
from gear_rig.model.config_load import load_config
model = assemble(load_config(sys.argv[1]))
def run(speed, torque):
    e = Engine(model, EngineSettings(sample_rate_hz=10000.0, initial_speed_rad_s=speed, initial_torque_n_m=torque,
                                     channels=("acc_b2a.x", "mesh12.force")), seed=3)
    e.set_speed_command(speed + 40.0, ramp_s=0.05)
    return np.vstack([e.step(700).data.copy(), e.step(900).data.copy()])
first = run(150.0, 300.0)
if sys.argv[3] == "warm":      # other operating points first, then the same one twice
    run(200.0, 100.0); run(150.0, 50.0); run(150.0, 300.0)
np.save(sys.argv[2], run(150.0, 300.0) if sys.argv[3] == "warm" else first)
"""


def test_shared_set_up_gives_the_samples_of_a_cold_process(tmp_path):
    """A fleet worker's engines share reductions, systems, start states (gear_rig/engine/core/shared.py): a run
    after runs at other operating points is the same bits as the same run alone in a new process."""
    out = {}
    for mode in ("cold", "warm"):
        path = tmp_path / f"{mode}.npy"
        subprocess.run([sys.executable, "-c", SHARED, str(DEFAULT_RIG), str(path), mode], check=True, timeout=300)
        out[mode] = np.load(path)
    np.testing.assert_array_equal(out["cold"], out["warm"])


def test_the_dataset_runner_computes_its_spec_s_channels(models, tmp_path):
    """A dataset run's engine computes the spec's channels only; its file holds them, in the spec's order, as the
    same samples as a run of every channel."""
    import dataclasses

    from gear_rig.dataset import expand, parse_spec, runner
    from gear_rig.recording.npz_run import load_npz_run
    from gear_rig.resources import default_config_path
    spec = parse_spec({"name": "c", "rigs": [str(default_config_path())], "duration_s": 0.05,
                       "sample_rate_hz": 4000.0, "channels": ["acc_b1a.y", "tacho", "gear3.x"], "format": "npz",
                       "design": {"speeds": [{"rpm": 1200}], "loads_n_m": [150.0], "faults": [{"kind": "healthy"}],
                                  "instances": 1, "noise_seeds": 1}}, "<test>", tmp_path)
    run = expand(spec)[0]
    settings = runner.engine_settings(run, runner.scenario_of(run)[0])
    assert settings.channels == ("acc_b1a.y", "tacho", "gear3.x")
    runner.write_run(run, tmp_path / "a.npz")
    got = load_npz_run(tmp_path / "a.npz")
    assert got.channel_names == ("time", "acc_b1a.y", "tacho", "gear3.x")
    whole = dataclasses.replace(run, channels=None)
    runner.write_run(whole, tmp_path / "b.npz")
    ref = load_npz_run(tmp_path / "b.npz")
    np.testing.assert_array_equal(got.samples, ref.samples[:, [ref.channel_names.index(c) for c in got.channel_names]])


def test_simulate_writes_only_the_channels_asked_for(tmp_path):
    from gear_rig.cli import main
    from gear_rig.recording.npz_run import load_npz_run
    common = ["simulate", "--speed-rpm", "2000", "--torque", "150", "--duration", "0.05", "--sample-rate", "8000"]
    assert main([*common, "--channels", "prox_b2a.y, tacho,mesh12.force", "--out", str(tmp_path / "a.npz")]) == 0
    assert main([*common, "--out", str(tmp_path / "b.npz")]) == 0
    a, b = load_npz_run(tmp_path / "a.npz"), load_npz_run(tmp_path / "b.npz")
    assert a.channel_names == ("time", "tacho", "mesh12.force", "prox_b2a.y")
    np.testing.assert_array_equal(a.samples, b.samples[:, [b.channel_names.index(c) for c in a.channel_names]])
    proc = subprocess.run([sys.executable, "-m", "gear_rig.cli", *common, "--channels", "tacho,,x",
                           "--out", str(tmp_path / "c.npz")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "--channels must be comma-separated" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_the_node_parameter_becomes_the_engine_s_channels():
    import dataclasses

    from gear_rig import engine as api
    from gear_rig.ros import params
    p = params.SimParams(**{name: spec.default for name, spec in params.PARAMETERS.items()})
    assert params.engine_settings(api, p, None).channels is None
    p = dataclasses.replace(p, channels="tacho, acc_b1a.x")
    assert params.engine_settings(api, p, None).channels == ("tacho", "acc_b1a.x")
