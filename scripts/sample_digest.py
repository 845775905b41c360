"""Digests (SHA-256) of the samples the rig produces, to prove that a refactoring changed no sample.

Runs a fixed set of cases through the public entry points and prints one digest per case:
- the engine (`gear_rig.engine.Engine`) on the paper's rig, the motor rig, the CM gearbox (its unit and day drawn
  from the seeds) and the spur pair, steady and through a
  speed ramp and a load step, with tooth faults, bearing defects, added unbalance and a bearing stiffness loss set
  while running, and with the seed's linear meshes;
- `gear-rig simulate` of a scenario to .npz and .mcap, and `simulate --from` of that recording (whose samples must
  equal the recording's: checked here too);
- `gear-rig dataset` of a small spec (the SHA-256 of every run file in its index).

    .venv/bin/python scripts/sample_digest.py --write before.json     # before the change
    .venv/bin/python scripts/sample_digest.py --compare before.json   # after: exit 1 if any digest moved

Digests are bit-for-bit: compare only runs of the same code path on the same machine and BLAS (the point is that a
change which moves code around moves no arithmetic).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
RPM = 2 * math.pi / 60
FAULTS = {
    "tooth_defects": [{"gear": "gear1", "tooth": 3, "kind": "crack", "depth_fraction": 0.4},
                      {"gear": "gear3", "tooth": 5, "kind": "chip", "size_mm": 1.0}],
    "bearing_defects": [{"bearing": "b1a", "kind": "outer", "size_mm": 0.5}],
    "added_unbalance": [{"body": "gear2", "unbalance_g_mm": 200.0, "phase_deg": 30.0}],
}


def _digest(a: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(a, dtype=np.float64).tobytes()).hexdigest()[:16]


def _engine_case(config: str, physics: str = "rig", fs: float = 20_000.0) -> str:
    from gear_rig.engine import Engine, EngineSettings, Faults
    from gear_rig.model.assembly import assemble
    from gear_rig.model.config_load import load_config

    model = assemble(load_config(REPO / "config" / config))
    eng = Engine(model, EngineSettings(sample_rate_hz=fs, initial_speed_rad_s=1500 * RPM, initial_torque_n_m=200.0,
                                       mesh_physics=physics, instance_seed=3), seed=7)
    h = hashlib.sha256()
    names = [g.name for g in model.config.gears]
    bearings = [b.name for b in model.config.bearings]
    faults = dict(FAULTS)
    faults["tooth_defects"] = [dict(t, gear=names[min(i, len(names) - 1)])
                               for i, t in enumerate(FAULTS["tooth_defects"][:len(names)])]
    faults["tooth_defects"] = [t for i, t in enumerate(faults["tooth_defects"])
                               if t["gear"] not in [u["gear"] for u in faults["tooth_defects"][:i]]]
    with_geometry = [b.name for b in model.config.bearings if getattr(b, "rolling_elements", None) is not None]
    faults["bearing_defects"] = [dict(FAULTS["bearing_defects"][0], bearing=b) for b in with_geometry[:1]]
    faults["added_unbalance"] = [dict(FAULTS["added_unbalance"][0], body=names[-1])]
    for step, (n, action) in enumerate([(2048, None), (1500, "faults"), (4096, "ramp"), (3000, "load"),
                                        (2500, "wear"), (4096, None)]):
        if action == "faults":
            eng.set_faults(Faults.from_dict(faults))
        elif action == "ramp":
            eng.set_speed_command(3000 * RPM, ramp_s=0.3)
        elif action == "load":
            eng.set_torque_command(500.0, ramp_s=0.05)
        elif action == "wear":
            eng.set_faults(Faults.from_dict(dict(faults, bearing_stiffness_loss=[{"bearing": bearings[-1],
                                                                                   "fraction": 0.3}])))
        block = eng.step(n)
        h.update(np.ascontiguousarray(block.data).tobytes())
        h.update(str(step).encode())
    h.update(",".join(c.name for c in eng.channels).encode())
    return h.hexdigest()[:16]


def _cli(*args: str) -> None:
    subprocess.run([sys.executable, "-m", "gear_rig.cli", *args], check=True, cwd=REPO,
                   stdout=subprocess.DEVNULL)


def _simulate_cases(tmp: Path) -> dict:
    from gear_rig.recording import load_run
    out = {}
    scenario = str(REPO / "config" / "scenarios" / "tooth_crack.yaml")
    npz, mcap, again = tmp / "a.npz", tmp / "a.mcap", tmp / "again.npz"
    _cli("simulate", "--scenario", scenario, "--duration", "1.2", "--sample-rate", "20000", "--seed", "5",
         "--instance-seed", "2", "--out", str(npz))
    _cli("simulate", "--scenario", scenario, "--duration", "1.2", "--sample-rate", "20000", "--seed", "5",
         "--instance-seed", "2", "--out", str(mcap))
    _cli("simulate", "--from", str(mcap), "--out", str(again))
    with np.load(npz) as z:
        out["simulate.npz"] = _digest(z["data"])
    rec = load_run(mcap)
    out["simulate.mcap"] = _digest(rec.samples)
    with np.load(again) as z:
        out["simulate --from"] = _digest(z["data"])
        if not np.array_equal(z["data"], rec.samples):
            out["simulate --from"] += " (DIFFERS FROM THE RECORDING)"
    return out


SPEC = """\
name: digest
rigs: [builtin]
duration_s: 0.3
sample_rate_hz: 10000.0
channels: [tacho, shaft1.speed, acc_b1a.x, acc_b2a.x, gear1.x, mesh12.force]
format: {fmt}
design:
  mode: grid
  speeds:
    - {{rpm: 1500}}
  loads_n_m: [200.0]
  faults:
    - {{kind: healthy}}
    - {{kind: tooth_crack, target: gear1, tooth: 3, sizes: [0.4]}}
    - {{kind: tooth_chip, target: gear3, tooth: 5, sizes: [1.5]}}
  onsets_s: [0.1]
  instances: 1
  noise_seeds: 1
"""


def _dataset_cases(tmp: Path) -> dict:
    import pyarrow.parquet as pq
    out = {}
    for fmt in ("mcap", "npz"):
        spec = tmp / f"spec_{fmt}.yaml"
        spec.write_text(SPEC.format(fmt=fmt), encoding="utf-8")
        _cli("dataset", str(spec), "--out", str(tmp / f"ds_{fmt}"), "--workers", "1")
        table = pq.read_table(tmp / f"ds_{fmt}" / "index.parquet").to_pylist()
        out[f"dataset.{fmt}"] = hashlib.sha256("".join(sorted(r["sha256"] for r in table)).encode()).hexdigest()[:16]
    return out


def digests() -> dict:
    out = {
        "engine default rig": _engine_case("three_shaft_rig.yaml"),
        "engine default rig 50 kHz": _engine_case("three_shaft_rig.yaml", fs=50_000.0),
        "engine default rig, linear meshes": _engine_case("three_shaft_rig.yaml", physics="linear"),
        "engine motor rig": _engine_case("motor_rig.yaml"),
        "engine CM gearbox": _engine_case("cm_rig.yaml"),
        "engine spur pair": _engine_case("spur_pair_rig.yaml"),
    }
    with tempfile.TemporaryDirectory() as tmp:
        out.update(_simulate_cases(Path(tmp)))
        out.update(_dataset_cases(Path(tmp)))
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", metavar="FILE", help="write the digests to FILE (JSON)")
    ap.add_argument("--compare", metavar="FILE", help="compare with the digests in FILE; exit 1 if any moved")
    args = ap.parse_args()
    now = digests()
    for k, v in now.items():
        print(f"{k:40s} {v}")
    if args.write:
        Path(args.write).write_text(json.dumps(now, indent=1) + "\n", encoding="utf-8")
    if args.compare:
        before = json.loads(Path(args.compare).read_text(encoding="utf-8"))
        moved = [k for k in sorted(set(before) | set(now)) if before.get(k) != now.get(k)]
        for k in moved:
            print(f"MOVED: {k}: {before.get(k)} -> {now.get(k)}")
        print("all digests equal" if not moved else f"{len(moved)} digest(s) moved")
        return 1 if moved else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
