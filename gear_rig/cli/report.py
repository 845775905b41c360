"""`gear-rig report`: figures and a short summary of a run (`gear-rig simulate` .npz, or any gear_rig .mcap).

Draws into DIR:
- waveforms.png: input speed with the speed and torque commands (the command topics, else the commands the
  engine applied), mesh forces, the strongest accelerometers and a gear centre (min/max envelopes);
- spectra.png: accelerometers and mesh forces. At constant speed, amplitude spectra (Hann, Welch-averaged over
  segments of at most 2^19 samples) with shaft 1x and mesh-frequency markers; when the speed varies, order
  spectra instead: each signal resampled to equal steps of the input shaft's angle (computed order tracking),
  with shaft and mesh orders as markers, so every marker sits on its line through the run-up;
- spectrogram.png (only when the speed varies) with mesh-order lines;
- orbits.png: gear-centre orbits over the last revolutions.

Memory is bounded whatever the run length: a recording is read twice, one chunk at a time (a survey of every
channel, then the chosen channels), through streaming summaries (``report_signals``).
"""

from __future__ import annotations

import contextlib
import json
import math
import sys
from pathlib import Path

import numpy as np

from gear_rig.cli import report_signals as sig
from gear_rig.cli.report_view import Survey, View, open_run
from gear_rig.errors import ConfigError
from gear_rig.topics import SPEED_TOPIC, TORQUE_TOPIC

SPEED_VARIES_FRACTION = 0.05     # order spectra and a spectrogram when (max - min) speed exceeds this share of max
MESH_HARMONICS = 3               # mesh markers: 1x .. this x
ORBIT_REVOLUTIONS = 4            # orbits over the last revolutions of each gear's shaft ...
ORBIT_MAX_S = 0.5                # ... but at most this long
MAX_SPECTRUM_SEGMENT = 2 ** 19   # samples per Welch segment (a shorter run is one segment)
MAX_REVS_PER_SEGMENT = 64        # order spectra: revolutions per segment (1/64-order bins)
MAX_FRAMES = 1200                # spectrogram columns



def register(sub) -> None:
    p = sub.add_parser("report", help="plots of a run: waveforms, spectra or order spectra, spectrogram, orbits",
                       description="Figures of a run (.npz from `gear-rig simulate`, or a gear_rig .mcap "
                                   "recording): waveforms with commands, spectra with shaft 1x and mesh-frequency "
                                   "markers (order spectra when the speed varies), a spectrogram with mesh-order "
                                   "lines when the speed varies, gear-centre orbits. Memory stays bounded for "
                                   "runs of any length.")
    p.add_argument("run", metavar="RUN", help="run file (.npz or .mcap)")
    p.add_argument("--plot", metavar="DIR", required=True, help="directory for the PNG files (replaced if present)")
    p.add_argument("--start", type=float, default=None, help="analyse from this time (s; default: run start)")
    p.add_argument("--end", type=float, default=None, help="analyse up to this time (s; default: run end)")
    p.add_argument("--channels", metavar="A,B,...", default=None,
                   help="waveform channels (comma-separated names; default: mesh forces, the strongest "
                        "accelerometers, the first gear's centre)")
    p.add_argument("--max-frequency", type=float, default=None,
                   help="upper frequency of spectra and spectrogram (Hz; default from the mesh frequencies)")
    p.add_argument("--json", action="store_true",
                   help='print only {"figures": [...]} on stdout (the summary goes to stderr)')
    p.set_defaults(func=run_report)


def _train(config_yaml: str):
    """(RigConfig, GearTrain) from the run's config, or (None, None) with a warning."""
    from gear_rig.model.config_load import parse_config
    from gear_rig.model.geartrain import resolve_gear_train
    if not config_yaml:
        print("gear-rig report: warning: the run carries no rig config; no mesh-frequency markers", file=sys.stderr)
        return None, None
    try:  # the recorded config is untrusted input too: it goes through the rig's YAML loader
        cfg = parse_config(config_yaml, "<run config>")
        return cfg, resolve_gear_train(cfg)
    except (ConfigError, RecursionError) as exc:
        reason = str(exc)[:200] if isinstance(exc, ConfigError) else "nested too deeply"
        print(f"gear-rig report: warning: the run's config does not parse ({reason}); no mesh markers",
              file=sys.stderr)
        return None, None


def _shafts(view: View, cfg) -> list[str]:
    if cfg is not None:
        return [s.name for s in cfg.shafts if view.has(f"{s.name}.speed")]
    return [n[:-6] for n in view.names if n.endswith(".speed") and view.units[n] == "rad/s"]


def _best_accelerometers(view: View) -> list[str]:
    """Per accelerometer (channels '<sensor>.<x|y|z>' in m/s^2) its direction with the largest std."""
    best: dict[str, tuple[float, str]] = {}
    for n in view.names:
        if view.units[n] != "m/s^2" or "." not in n:
            continue
        sensor = n.rsplit(".", 1)[0]
        s = float(view.std[view.index[n]])
        if sensor not in best or s > best[sensor][0]:
            best[sensor] = (s, n)
    return [name for _, name in best.values()]


def _fault_label(faults: dict) -> str:
    parts = [f"{d.get('kind', 'defect')} {d.get('gear')} tooth {d.get('tooth')} ({d.get('severity', 0):g})"
             for d in faults.get("tooth_defects", [])]
    parts += [f"+{u.get('unbalance_g_mm', 0):g} g mm on {u.get('body')}" for u in faults.get("added_unbalance", [])]
    parts += [f"{b.get('bearing')} -{100 * b.get('fraction', 0):g}% k"
              for b in faults.get("bearing_stiffness_loss", [])]
    return ", ".join(parts) or "healthy"


def _faults_of(payload) -> dict:
    faults = payload.get("faults", payload) if isinstance(payload, dict) else {}
    return faults if isinstance(faults, dict) else {}


def _fault_times(run, t_first: float) -> list[tuple[float, str]]:
    """Fault changes after the start (the state at t = 0 is in the titles)."""
    out = []
    for i, (t, payload) in enumerate(run.fault_timeline):
        if i == 0 and t <= t_first + 1e-12:
            continue
        try:
            out.append((float(t), _fault_label(_faults_of(payload))))
        except (TypeError, ValueError, AttributeError):
            out.append((float(t), "fault change (unreadable label)"))
    return out


def _frequencies(view: View, cfg, train) -> tuple[dict, dict]:
    """Mean shaft frequencies (Hz) and mesh (driving shaft, teeth, frequency Hz) from the mean |speed|."""
    shafts = {s: view.mean_abs(f"{s}.speed") / (2 * math.pi) for s in _shafts(view, cfg)}
    meshes = {}
    if train is not None:
        shaft_of = {g.name: g.shaft for g in cfg.gears}
        for m in train.meshes:
            s = shaft_of[m.driving_gear]
            if s in shafts:
                meshes[m.name] = (s, m.driving_teeth, m.driving_teeth * shafts[s])
    return shafts, meshes


def _commands(run, fs: float) -> tuple[np.ndarray | None, np.ndarray | None, str]:
    """(speed command [n, 2] (t, rad/s), torque command [n, 2] (t, N m), origin): the command topics, else the
    commands the engine applied (recorded on applied_commands with their sample index)."""
    speed, torque = run.commands.get(SPEED_TOPIC), run.commands.get(TORQUE_TOPIC)
    have = [c for c in (speed, torque) if c is not None and len(c)]
    if have or not run.applied or not fs > 0:
        return (speed if speed is not None and len(speed) else None,
                torque if torque is not None and len(torque) else None, "")

    def series(kind: str) -> np.ndarray | None:
        rows = [(k / fs, float(v)) for k, what, v in run.applied if what == kind and isinstance(v, int | float)]
        return np.array(rows, dtype=np.float64).reshape(-1, 2) if rows else None

    return series("speed"), series("torque"), " (applied)"


def run_report(args) -> int:
    if args.json:
        with contextlib.redirect_stdout(sys.stderr):
            written = _report(args)
        print(json.dumps({"figures": [str(p) for p in written]}))
    else:
        _report(args)
    return 0


def _report(args) -> list:
    from gear_rig.plots import report as plots

    if not Path(args.run).is_file():
        from gear_rig.errors import RecordingError
        raise RecordingError(f"cannot read {args.run}: no such file")
    run = open_run(args.run, args.start, args.end)
    survey = Survey()
    for block in run.blocks():
        survey.add(block)
    view = View(run, survey, args.start, args.end)
    cfg, train = _train(run.config_yaml)
    out = Path(args.plot)
    name = Path(args.run).name
    shafts, meshes = _frequencies(view, cfg, train)
    input_shaft = cfg.drive.shaft if cfg is not None and cfg.drive.shaft in shafts else (
        next(iter(shafts)) if shafts else None)
    faults = _fault_times(run, view.t0)
    fault_views = [(t, label) for t, label in faults if view.t0 <= t <= view.t1]
    start_faults = _fault_label(_faults_of(run.fault_timeline[0][1])) if run.fault_timeline else "unknown"
    mean_rpm = shafts[input_shaft] * 60 if input_shaft else float("nan")
    t_end = view.t1 + 1 / view.fs
    head = f"{name}: {view.t0:.3g}-{t_end:.3g} s at {view.fs:g} Hz"

    print(f"{name}: {view.n} samples x {len(view.names)} channels at {view.fs:g} Hz "
          f"({view.n / view.fs:g} s); analysed {view.t0:g}-{t_end:g} s")
    varies = False
    if input_shaft:
        lo, hi = (x * 60 / (2 * math.pi) for x in view.abs_range(f"{input_shaft}.speed"))
        varies = (hi - lo) > SPEED_VARIES_FRACTION * max(hi, 1e-9)
        print(f"input speed ({input_shaft}): mean {mean_rpm:.1f} rpm, range {lo:.1f}-{hi:.1f} rpm")
    for s, f in shafts.items():
        print(f"  {s} 1x: {f:.2f} Hz")
    for m, (s, z, f) in meshes.items():
        print(f"  {m} mesh ({z} teeth on {s}): {f:.2f} Hz" + (" at the mean speed" if varies else ""))
    if cfg is not None:
        from gear_rig.model.geartrain import tooth_pairing
        for p in tooth_pairing(cfg):       # hunting tooth or not: whether a gear's fault stays in its own TSA
            what = ("hunting tooth (every tooth meets every tooth)" if p.hunting else
                    f"common factor {p.common_factor}: the same teeth meet again every {p.revolutions_a} turn(s)")
            print(f"  {p.mesh} teeth {p.teeth_a}:{p.teeth_b}: {what}")
    print(f"faults at start: {start_faults}")
    for t, label in faults:
        print(f"  fault change at {t:g} s: {label}")
    if run.gaps:
        print(f"warning: {len(run.gaps)} gap(s) between recorded blocks", file=sys.stderr)
    if getattr(run, "truncated", False):   # an .npz is complete or absent
        print(f"gear-rig report: warning: {args.run} was not closed properly (cut short); the report covers its "
              f"readable samples up to {view.t0 + view.n / view.fs:g} s (gear-rig repair finishes the file)",
              file=sys.stderr)

    accs = sorted(_best_accelerometers(view), key=lambda n: -float(view.std[view.index[n]]))
    forces = [n for n in view.names if n.endswith(".force") and view.units[n] == "N"]
    spec_channels = sorted(_best_accelerometers(view)) + forces
    gear_names = [g.name for g in cfg.gears] if cfg is not None else sorted(
        {n[:-2] for n in view.names if n.endswith(".x") and view.units[n] == "m" and not n.startswith("prox_")})
    orbit_gears = [g for g in gear_names if view.has(f"{g}.x") and view.has(f"{g}.y")]
    written = [_waveforms(args, view, run, cfg, accs, forces, input_shaft, fault_views, head, start_faults, out)]

    # pass 2: the chosen channels only
    fmax_mesh = max([f for _, _, f in meshes.values()] or [max(shafts.values() or [0.0]) * 20])
    fmax = args.max_frequency or min(view.fs / 2, max(500.0, (MESH_HARMONICS + 0.4) * fmax_mesh))
    angle = f"{input_shaft}.angle" if input_shaft and view.has(f"{input_shaft}.angle") else None
    order_mode = varies and input_shaft is not None
    sg_channels = (([accs[0]] if accs else []) + forces[:1]) if varies else []
    gear_shaft = {g.name: g.shaft for g in cfg.gears} if cfg is not None else {}
    spans = {}
    for g in orbit_gears:
        f_rev = shafts.get(gear_shaft.get(g, ""), 0.0)
        spans[g] = max(2, round(min(ORBIT_MAX_S, ORBIT_REVOLUTIONS / f_rev if f_rev > 0 else ORBIT_MAX_S) * view.fs))
    orbit_channels = [c for g in orbit_gears for c in (f"{g}.x", f"{g}.y")]
    speed_channel = f"{input_shaft}.speed" if input_shaft else None
    chosen = list(dict.fromkeys(spec_channels + sg_channels + orbit_channels
                                + ([angle] if order_mode and angle else [])
                                + ([speed_channel] if order_mode and not angle and speed_channel else [])))
    col = {c: i + 1 for i, c in enumerate(chosen)}
    spec_cols = [col[c] for c in spec_channels]
    welch = orders = None
    if spec_channels and not order_mode:
        welch = sig.Welch(len(spec_cols), MAX_SPECTRUM_SEGMENT, view.n)
    if spec_channels and order_mode:
        orders, max_order, ratio = _order_setup(view, shafts, meshes, input_shaft, angle, len(spec_cols))
    frames = {}
    if sg_channels:
        nper = int(2 ** np.clip(np.round(np.log2(view.n / 60.0)), 8, 14))
        nper = min(nper, view.n)
        hop = max(nper // 4, math.ceil(max(view.n - nper, 1) / MAX_FRAMES))
        hi_mesh = max([h * z * view.abs_range(f"{s}.speed")[1] / (2 * math.pi)
                       for s, z, _ in meshes.values() for h in (1, 2)] or [fmax])
        fmax_sg = args.max_frequency or min(view.fs / 2, max(500.0, 1.15 * hi_mesh))
        max_bin = int(np.searchsorted(np.fft.rfftfreq(nper, 1 / view.fs), fmax_sg, side="right"))
        frames = {c: sig.Frames(nper, hop, max(max_bin, 2), view.fs) for c in sg_channels}
    tails = {g: sig.Tail(spans[g], 2) for g in orbit_gears}
    theta = 0.0
    for block in run.blocks(chosen):
        if welch is not None:
            welch.add(block[:, spec_cols])
        if orders is not None:
            if angle:
                a = block[:, col[angle]]
            else:  # integrate the speed (trapezoid), continuing across blocks
                w = block[:, col[speed_channel]]
                a = theta + np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) / view.fs)])
                theta = float(a[-1]) + float(w[-1]) / view.fs
            orders.add(a, block[:, spec_cols])
        for c, fr in frames.items():
            fr.add(block[:, 0], block[:, col[c]])
        for g, tail in tails.items():
            tail.add(block[:, [col[f"{g}.x"], col[f"{g}.y"]]])

    if welch is not None:
        amp = welch.amplitude()
        f = np.fft.rfftfreq(welch.segment if welch.segments else view.n, 1 / view.fs)[:amp.shape[0]]
        markers = _frequency_markers(plots, shafts, meshes)
        spectra = [(c, view.units[c], f, amp[:, k]) for k, c in enumerate(spec_channels)]
        bins = welch.bin_width(view.fs)
        fig = plots.spectra_figure(spectra, markers, fmax,
                                   f"{head} - spectra (Hann, {bins:.2g} Hz bins"
                                   f"{f', {welch.segments} segments averaged' if welch.segments > 1 else ''}; "
                                   f"markers at the speed {mean_rpm:.0f} rpm, constant within 5 %)")
        written.append(_save(fig, out / "spectra.png"))
    if orders is not None:
        amp = orders.amplitude()
        o = orders.orders()[:amp.shape[0]]
        markers = _order_markers(plots, shafts, meshes, input_shaft, ratio)
        spectra = [(c, view.units[c], o, amp[:, k]) for k, c in enumerate(spec_channels)]
        segment_revs = orders.welch.segment // orders.per_rev
        fig = plots.spectra_figure(
            spectra, markers, max_order,
            f"{head} - order spectra: resampled to {input_shaft}'s angle ({orders.per_rev}/rev, 1/{segment_revs}-order "
            f"bins), speed {view.abs_range(speed_channel)[0] * 30 / math.pi:.0f}-"
            f"{view.abs_range(speed_channel)[1] * 30 / math.pi:.0f} rpm; markers: shaft and mesh orders",
            x_label=f"order of {input_shaft} [cycles per revolution]")
        written.append(_save(fig, out / "spectra.png"))
        print(f"speed varies: order spectra of {input_shaft} instead of frequency spectra")
    if frames:
        lines = []
        shaft_of = {g.name: g.shaft for g in cfg.gears} if cfg is not None else {}
        for i, m in enumerate(train.meshes if train is not None else ()):
            s = shaft_of[m.driving_gear]
            if not view.has(f"{s}.speed"):
                continue
            for h in (1, 2):
                lines.append(plots.OrderLine(f"{m.name} {h}x (order {h * m.driving_teeth} of {s})",
                                             h * m.driving_teeth, view.env.t,
                                             view.bin_mean[:, view.index[f"{s}.speed"]],
                                             plots.MESH_COLOURS[i % len(plots.MESH_COLOURS)]))
        panels = []
        for c, fr in frames.items():
            t, fq, a = fr.result()
            panels.append((c, view.units[c], t, fq, a))
        lo, hi = view.abs_range(speed_channel)
        fig = plots.spectrogram_figure(panels, lines, float(panels[0][3][-1]) if len(panels[0][3]) else fmax,
                                       (view.t0, t_end), f"{head} - spectrogram, speed {lo * 30 / math.pi:.0f}-"
                                                         f"{hi * 30 / math.pi:.0f} rpm", fault_views)
        written.append(_save(fig, out / "spectrogram.png"))
    elif not varies:
        (out / "spectrogram.png").unlink(missing_ok=True)  # a stale one from an earlier report would mislead
        print("speed constant within 5 %: no spectrogram")

    orbits = [(g, tails[g].rows[:, 0], tails[g].rows[:, 1]) for g in orbit_gears if len(tails[g].rows)]
    if orbits:
        fig = plots.orbits_figure(orbits, f"{head} - gear-centre orbits over the last "
                                          f"{ORBIT_REVOLUTIONS} revolutions (max {ORBIT_MAX_S:g} s)")
        written.append(_save(fig, out / "orbits.png"))
    return written


def _order_setup(view: View, shafts: dict, meshes: dict, input_shaft: str, angle: str | None, channels: int):
    """(OrderWelch, highest order drawn, speed ratio of each shaft to the input shaft)."""
    base = shafts[input_shaft] or 1e-9
    ratio = {s: f / base for s, f in shafts.items()}
    top = max([z * ratio[s] for s, z, _ in meshes.values()] or [20 * max(ratio.values())])
    max_order = (MESH_HARMONICS + 0.4) * top
    per_rev = int(2 ** math.ceil(math.log2(max(64.0, 2.5 * max_order))))
    revs = base * view.n / view.fs  # the angle channel is wrapped: revolutions from the mean speed
    per_segment = int(np.clip(2 ** math.floor(math.log2(max(revs / 2, 1.0))), 4, MAX_REVS_PER_SEGMENT))
    direction = float(np.sign(np.sum(view.bin_mean[:, view.index[f"{input_shaft}.speed"]] * view.env.count)) or 1.0)
    return sig.OrderWelch(channels, per_rev, per_segment, direction), max_order, ratio


def _frequency_markers(plots, shafts: dict, meshes: dict) -> list:
    markers = []
    for i, (s, f) in enumerate(shafts.items()):
        markers.append(plots.Marker(f, f"{s} 1x ({f:.1f} Hz)", plots.SHAFT_COLOURS[i % len(plots.SHAFT_COLOURS)], ":"))
    for i, (m, (_, _, f)) in enumerate(meshes.items()):
        colour = plots.MESH_COLOURS[i % len(plots.MESH_COLOURS)]
        for h in range(1, MESH_HARMONICS + 1):
            label = f"{m} {h}x" + (f" ({f:.1f} Hz)" if h == 1 else "")
            markers.append(plots.Marker(h * f, label, colour, "--" if h == 1 else "-."))
    return markers


def _order_markers(plots, shafts: dict, meshes: dict, input_shaft: str, ratio: dict) -> list:
    markers = []
    for i, s in enumerate(shafts):
        markers.append(plots.Marker(ratio[s], f"{s} 1x (order {ratio[s]:.3g})",
                                    plots.SHAFT_COLOURS[i % len(plots.SHAFT_COLOURS)], ":"))
    for i, (m, (s, z, _)) in enumerate(meshes.items()):
        colour = plots.MESH_COLOURS[i % len(plots.MESH_COLOURS)]
        for h in range(1, MESH_HARMONICS + 1):
            order = h * z * ratio[s]
            label = f"{m} {h}x" + (f" (order {order:.4g})" if h == 1 else "")
            markers.append(plots.Marker(order, label, colour, "--" if h == 1 else "-."))
    return markers


def _waveforms(args, view: View, run, cfg, accs, forces, input_shaft, fault_views, head, start_faults, out):
    from gear_rig.plots import report as plots

    if args.channels:
        chosen = [c.strip() for c in args.channels.split(",") if c.strip()]
        bad = [c for c in chosen if not view.has(c)]
        if bad:
            raise ConfigError(f"--channels: no channel(s) {bad}; the run has {view.names}")
    else:
        chosen = forces + accs[:3]
        gears = [g.name for g in cfg.gears] if cfg is not None else []
        if gears and view.has(f"{gears[0]}.x"):
            chosen += [f"{gears[0]}.x", f"{gears[0]}.y"]
        if not chosen and input_shaft is None:  # not a rig's channel set: draw what there is
            chosen = view.names[1:7]
    by_unit: dict[str, list] = {}
    for c in chosen:
        unit, scale = (view.units[c], 1.0) if view.units[c] != "m" else ("µm", 1e6)
        by_unit.setdefault(unit, []).append(view.trace(c, scale=scale))
    panels = [(f"[{u}]", traces) for u, traces in by_unit.items()]
    speed_panel = None
    if input_shaft is not None:
        speed_cmd, torque_cmd, origin = _commands(run, view.fs)
        if speed_cmd is not None:
            speed_cmd = np.column_stack([speed_cmd[:, 0], np.abs(speed_cmd[:, 1]) * 60 / (2 * math.pi)])
        i = view.index[f"{input_shaft}.speed"]
        rpm = plots.Trace("input speed", view.env.t, np.abs(view.bin_mean[:, i]) * 60 / (2 * math.pi))
        speed_panel = (rpm, torque_cmd, speed_cmd, origin)
    fig = plots.waveforms_figure(panels, (view.t0, view.t1 + 1 / view.fs), fault_views,
                                 f"{head} - waveforms (faults at start: {start_faults})", speed_panel)
    return _save(fig, out / "waveforms.png")


def _save(fig, path: Path) -> Path:
    from gear_rig.plots.report import close
    from gear_rig.recording import files

    try:
        with files.output_file(path, overwrite=True) as f:  # replaces a figure, never writes through a link
            fig.savefig(f, dpi=110, format="png")
    finally:
        close(fig)
    print(f"wrote {path}", file=sys.stderr)
    return path
