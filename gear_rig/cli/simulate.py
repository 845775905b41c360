"""`gear-rig simulate`: run the time-domain engine offline and write every channel to .npz or .mcap.

Both outputs carry channel names and units, the rig configuration, the run parameters (sample rate, seed,
version, scenario), the speed/torque command timeline and the fault timeline; their layout is
`gear_rig.recording.sinks`' (docs/engine.md), the run itself `gear_rig.recording.offline.write_run_file`. This module
parses the options and prints the summary.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from gear_rig.cli.common import RPM_TO_RAD_S, add_config_argument, load_model, positive_int
from gear_rig.errors import ConfigError

DEFAULT_BLOCK_SAMPLES = 8192
FORCE_HINT = "give --force to replace it"
PROGRESS_DELAY_S = 2.0          # the bar appears only once a run has taken this much wall time


def register(sub) -> None:
    p = sub.add_parser("simulate", help="offline time-domain run (speed/torque scenario, faults) to .npz or .mcap",
                       description="Run the time-domain engine offline (as fast as it goes) and write every "
                                   "channel, the config and the command/fault timeline to .npz or .mcap.")
    add_config_argument(p, rig="cm")
    p.add_argument("--scenario", metavar="FILE", help="scenario YAML (timetable of speed, torque, faults)")
    p.add_argument("--from", dest="from_run", metavar="RUN.mcap",
                   help="re-run a gear_rig recording sample for sample: its config, engine settings, seed and "
                        "applied commands/faults (CONFIG, --scenario and the run options must not be given)")
    p.add_argument("--duration", type=float, default=None, help="simulated time (s; with --from: the recording's)")
    p.add_argument("--sample-rate", type=float, default=50_000.0, help="sample rate (Hz, default 50000)")
    p.add_argument("--speed-rpm", type=float, default=0.0, help="initial input-shaft speed (rpm, signed)")
    p.add_argument("--torque", type=float, default=0.0, help="initial load torque (N m)")
    p.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
    p.add_argument("--instance-seed", type=int, default=0,
                   help="which physical gearbox of the drawing: seeds the tooth errors (default 0), independent of "
                        "--seed")
    p.add_argument("--channels", metavar="A,B,...", default=None,
                   help="compute and write only these channels (comma-separated names, e.g. tacho,acc_b1a.x; time is "
                        "always first, the others in the engine's order); default: every channel")
    p.add_argument("--start-transient", action="store_true",
                   help="start from rest (the start transient) instead of the run's steady state "
                        "(docs/variability.md, 'Clean starts')")
    p.add_argument("--block", type=positive_int, default=None,
                   help="samples per engine step (default 8192; with --from: the recording's)")
    p.add_argument("--block-duration", type=float, default=0.01,
                   help="simulated time per .mcap vibration message (s, default 0.01 as the sim node; "
                        "capped so a message stays < 512 KB)")
    p.add_argument("--out", required=True, help="output file: .npz or .mcap (created exclusively, mode 0644)")
    p.add_argument("--force", action="store_true", help="replace --out if it exists")
    p.add_argument("--min-free-mb", type=float, default=None, metavar="MB",
                   help="stop writing when the disk has less free (an .mcap is then finished with what was run; "
                        "0: no floor; default 256)")
    p.set_defaults(func=run_simulate)


def channel_list(text: str | None) -> tuple[str, ...] | None:
    """The --channels option as names (None: every channel); the engine checks that they exist."""
    if text is None:
        return None
    names = tuple(n.strip() for n in text.split(","))
    if not text.strip() or any(not n for n in names):
        raise ConfigError(f"--channels must be comma-separated channel names, got {text!r}")
    return names


# -- the run ----------------------------------------------------------------------------------------------------
def _progress(total: int):
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is a dependency
        return None
    return tqdm(total=total, unit="sample", unit_scale=True, file=sys.stderr, delay=PROGRESS_DELAY_S,
                disable=not sys.stderr.isatty(), desc="simulate", leave=False)


def _floor(args) -> dict:
    """write_run_file's free-space floor from --min-free-mb (gear_rig.recording.diskspace)."""
    if args.min_free_mb is None:
        return {}
    if not 0 <= args.min_free_mb <= 1e9:
        raise ConfigError(f"--min-free-mb must be in [0, 1e9], got {args.min_free_mb:g}")
    return {"min_free_bytes": round(args.min_free_mb * 1e6)}


def run_simulate(args) -> int:
    if args.from_run:
        return _run_from_recording(args)
    from gear_rig import __version__
    from gear_rig.engine import Engine, EngineSettings, Scenario, load_scenario, run_scenario
    from gear_rig.engine.scenario.actions import settings_to_dict
    from gear_rig.recording.offline import run_file_kind, write_run_file

    if args.duration is None:
        raise ConfigError("--duration is required (unless --from re-runs a recording)")
    if not args.duration > 0:
        raise ConfigError(f"--duration must be > 0 s, got {args.duration:g}")
    if not args.sample_rate > 0:
        raise ConfigError(f"--sample-rate must be > 0 Hz, got {args.sample_rate:g}")
    if not args.block_duration > 0:
        raise ConfigError(f"--block-duration must be > 0 s, got {args.block_duration:g}")
    out = Path(args.out)
    run_file_kind(out)
    model = load_model(args)
    if args.scenario:
        scenario = load_scenario(args.scenario)
        scenario.check_faults(model, args.scenario)
        from gear_rig.model.config_load import read_document
        scenario_yaml = read_document(args.scenario, "scenario")
    else:
        scenario, scenario_yaml = Scenario("constant", ()), ""
    fs = float(args.sample_rate)
    speed0, torque0 = scenario.initial_state(args.speed_rpm * RPM_TO_RAD_S, float(args.torque))
    if args.instance_seed < 0:
        raise ConfigError(f"--instance-seed must be >= 0, got {args.instance_seed}")
    engine = Engine(model, EngineSettings(sample_rate_hz=fs, initial_speed_rad_s=speed0,
                                          initial_torque_n_m=torque0, instance_seed=args.instance_seed,
                                          channels=channel_list(args.channels),
                                          start_at_equilibrium=not args.start_transient),
                    seed=args.seed)
    n_total = round(args.duration * fs)
    if n_total < 1:
        raise ConfigError(f"--duration {args.duration:g} s is shorter than one sample at {fs:g} Hz")
    block = args.block or DEFAULT_BLOCK_SAMPLES
    parameters = {
        "sample_rate_hz": fs, "duration_s": n_total / fs, "seed": args.seed, "instance_seed": args.instance_seed,
        "version": __version__,
        "initial_speed_rad_s": speed0, "initial_torque_n_m": torque0, "config": args.config or "",
        "scenario": args.scenario or "", "scenario_name": scenario.name, "scenario_yaml": scenario_yaml,
        "n_modes": engine.n_modes, "max_mode_frequency_hz": engine.settings.cutoff_hz,
        "motor_time_constant_s": engine.settings.motor_time_constant_s,
        "max_accel_rad_s2": engine.settings.max_accel_rad_s2, "source": "gear-rig simulate",
        "engine_block_samples": block,
    }
    bar = _progress(n_total)
    try:
        info = write_run_file(out, engine, lambda log: run_scenario(log, scenario, n_total / fs, block), n_total,
                              config_yaml=model.config.source_yaml, parameters=parameters, seed=args.seed,
                              settings_json=json.dumps(settings_to_dict(engine.settings, engine.sensors),
                                                       sort_keys=True),
                              message_duration_s=args.block_duration, overwrite=args.force, hint=FORCE_HINT,
                              **_floor(args),
                              on_block=bar.update if bar is not None else None)
    finally:
        if bar is not None:
            bar.close()
    log = info.log
    print(f"wrote {out}: {n_total} samples x {len(info.channel_names)} channels at {fs:g} Hz, {n_total / fs:g} s "
          f"({engine.n_modes} modes, seed {args.seed}, {len(log.speed)} speed / {len(log.torque)} torque "
          f"command(s), {len(log.faults) - 1} fault change(s))")
    return 0


def _run_from_recording(args) -> int:
    """Re-run a recording from its own config, engine settings, seed and applied actions."""
    from gear_rig.engine import Engine
    from gear_rig.engine.scenario.actions import replay_actions, settings_from_dict
    from gear_rig.model.assembly import assemble
    from gear_rig.model.config_load import parse_config
    from gear_rig.recording.offline import run_file_kind, write_run_file
    from gear_rig.recording.reproduce import read_run_inputs

    clashing = [flag for flag, given in (("CONFIG", args.config), ("--scenario", args.scenario),
                                         ("--sample-rate", args.sample_rate != 50_000.0), ("--seed", args.seed),
                                         ("--instance-seed", args.instance_seed), ("--channels", args.channels),
                                         ("--start-transient", args.start_transient),
                                         ("--speed-rpm", args.speed_rpm), ("--torque", args.torque)) if given]
    if clashing:
        raise ConfigError(f"--from takes everything from the recording; drop {', '.join(clashing)}")
    out = Path(args.out)
    run_file_kind(out)
    inputs = read_run_inputs(args.from_run)
    try:  # the recorded config is untrusted input too: it goes through the rig's YAML loader
        config = parse_config(inputs.config_yaml, source=f"{args.from_run} (recorded config)")
    except RecursionError:
        raise ConfigError(f"{args.from_run} (recorded config) is nested too deeply to be read") from None
    model = assemble(config)
    settings = settings_from_dict(inputs.engine_settings)
    fs = settings.sample_rate_hz
    n_total = inputs.n_samples if args.duration is None else round(args.duration * fs)
    engine = Engine(model, settings, seed=inputs.seed)
    parameters = {"sample_rate_hz": fs, "duration_s": n_total / fs, "seed": inputs.seed, "source": "gear-rig simulate",
                  "reproduces": str(args.from_run)}
    block = args.block or inputs.block_samples
    info = write_run_file(out, engine, lambda log: replay_actions(log, inputs.actions, n_total, block), n_total,
                          config_yaml=inputs.config_yaml, parameters=parameters, seed=inputs.seed,
                          settings_json=json.dumps(inputs.engine_settings, sort_keys=True),
                          message_duration_s=inputs.block_samples / fs, record_applied=False,
                          overwrite=args.force, hint=FORCE_HINT, **_floor(args))
    print(f"wrote {out}: {n_total} samples x {len(info.channel_names)} channels at {fs:g} Hz re-run from "
          f"{args.from_run} ({len(inputs.actions)} applied action(s), seed {inputs.seed})")
    return 0
