"""`gear-rig response`: steady-state unbalance / transmission-error response over a speed range."""

from __future__ import annotations

import numpy as np

from gear_rig.cli.common import (
    MAX_COUNT,
    MAX_RPM,
    RPM_TO_RAD_S,
    add_config_argument,
    emit_json,
    load_model,
    positive_int,
    save_figure,
)
from gear_rig.errors import ConfigError

DEFAULT_TORQUE_N_M = 100.0   # the stated load of the transmission-error response when --torque is not given


def register(sub) -> None:
    p = sub.add_parser("response", help="steady-state forced response: dynamic mesh force and gear amplitudes "
                                        "versus speed (amplitudes are 0-peak; harmonics of different "
                                        "frequencies add by magnitude)")
    add_config_argument(p)
    p.add_argument("--excitation", choices=("unbalance", "te", "both"), default="both",
                   help="unbalance (each shaft's 1x incl. eccentric-mesh terms), te (transmission error at each "
                        "mesh frequency and order, incl. loaded TE), or both (default)")
    p.add_argument("--rpm", nargs=3, metavar=("LO", "HI", "N"), required=True,
                   help="input-shaft speeds: N points from LO to HI rpm (signed, non-zero, one sign)")
    p.add_argument("--modes", type=positive_int, default=None,
                   help="modal superposition with this many complex modes (default: fast reduced solver)")
    p.add_argument("--method", choices=("reduced", "direct", "modal"), default=None,
                   help="solver (default reduced; modal when --modes is given)")
    p.add_argument("--torque", type=float, default=None, metavar="N_M",
                   help=f"output load torque (N m) for the loaded TE (default {DEFAULT_TORQUE_N_M:g}, stated in the "
                        "output)")
    p.add_argument("--instance-seed", type=int, default=None, metavar="N",
                   help="include gearbox N's ISO 1328 tooth errors, drawn by the engine's code (the gearbox of "
                        "`simulate --instance-seed N`; simulate's default is 0): lines at shaft orders around every "
                        "mesh frequency; default: ideal teeth, as the output says")
    p.add_argument("--mesh-orders", type=positive_int, default=None, metavar="K",
                   help="harmonic balance of time-varying meshes: lines up to K x the highest mesh frequency "
                        "(default 8; the output states how far the lines changed with a wider set)")
    p.add_argument("--json", action="store_true", help="print only JSON on stdout")
    p.add_argument("--plot", metavar="PNG", help="draw mesh force and gear amplitude versus speed (and orbits)")
    p.add_argument("--orbits", type=float, metavar="RPM", help="also compute gear-centre orbits at this speed")
    p.set_defaults(func=run)


def _speeds(args) -> np.ndarray:
    try:
        lo, hi, n = float(args.rpm[0]), float(args.rpm[1]), int(args.rpm[2])
    except ValueError:
        lo = hi = n = 0
    if (n < 1 or n > MAX_COUNT or lo == 0 or hi == 0 or np.sign(lo) != np.sign(hi)
            or not max(abs(lo), abs(hi)) <= MAX_RPM):  # NaN fails this too
        raise ConfigError(f"--rpm needs LO, HI non-zero with one sign, |LO|, |HI| <= {MAX_RPM:.0f} and N in "
                          f"1..{MAX_COUNT}, got {' '.join(args.rpm)[:80]}")
    return np.linspace(lo, hi, n)


def _peak_json(p) -> dict:
    """A mesh-force peak keeps its keys `mesh` and `force_n`; a gear or disk peak has `body`, `axis`, `amplitude_m`."""
    out = {"rpm": p.rpm, "curve": p.curve, "harmonic": p.harmonic, "mode_index": p.mode_index + 1,
           "frequency_hz": p.frequency_hz}
    if p.unit == "N":
        out.update(quantity="mesh_force", mesh=p.curve, force_n=p.amplitude)
    else:
        body, _, axis = p.curve.rpartition(".")
        out.update(quantity="amplitude", body=body, axis=axis, amplitude_m=p.amplitude)
    return out


def _peak_lines(peaks) -> list:
    """(label, amplitude text, peak) per printed line: each mesh-force peak alone; the x/y/z peaks of one body at
    one speed, harmonic and mode on one line ("gear1 x, y" with both amplitudes)."""
    lines, groups = [], {}
    for p in peaks:
        if p.unit == "N":
            lines.append([p.curve, f"{p.amplitude:.4g} N", p])
            continue
        body, _, axis = p.curve.rpartition(".")
        key = (body, p.input_speed_rad_s, p.harmonic, p.mode_index)
        if key not in groups:
            groups[key] = [body, [], p]
            lines.append(groups[key])
        groups[key][1].append((axis, p.amplitude))
    return [(label, amp, p) if isinstance(amp, str) else
            (f"{label} {', '.join(a for a, _ in amp)}", ", ".join(f"{a} {v:.3g}" for a, v in amp) + " m", p)
            for label, amp, p in lines]


def _tables(model, args):
    """The engine's tables of the rig's contact meshes for gearbox --instance-seed (their tooth errors), or None
    when the rig has no time-varying meshes."""
    from gear_rig.analysis.periodic import parametric_meshes
    if not parametric_meshes(model):
        return None
    if args.instance_seed is not None and args.instance_seed < 0:
        raise ConfigError(f"--instance-seed must be >= 0, got {args.instance_seed}")
    from gear_rig.engine import EngineSettings
    from gear_rig.engine.mesh.tables import build_mesh_tables
    settings = EngineSettings(instance_seed=args.instance_seed or 0, tooth_errors=args.instance_seed is not None)
    return [t for t in build_mesh_tables(model, settings) if t.model == 1]


def _complex(z) -> list:
    return [[float(v.real), float(v.imag)] for v in np.ravel(z)]


def _lines_json(model, res) -> list:
    """Every harmonic's complex 0-peak amplitude per speed (signal Re(X e^{i w t}), [re, im] pairs): the mesh
    forces and each gear and disk centre's x, y, z."""
    out = []
    for h, name in enumerate(res.harmonic_names):
        bodies = {}
        for b in model.config.rigid_bodies:
            d = model.gear_dofs(b.name)
            bodies[b.name] = {axis: _complex(res.displacement[:, h, int(d[i])]) for i, axis in enumerate("xyz")}
        out.append({"name": name, "input_order": float(res.frequency_ratios[h]),
                    "mesh_force_n": {m: _complex(res.mesh_force[:, h, k]) for k, m in enumerate(res.mesh_names)},
                    "displacement_m": bodies})
    return out


def run(args) -> int:
    from gear_rig.analysis.response import forced_response, gear_amplitudes_m, orbit, response_peaks
    rpm = _speeds(args)
    model = load_model(args)
    method = args.method or ("modal" if args.modes else "reduced")
    torque = DEFAULT_TORQUE_N_M if args.torque is None else args.torque
    tables = _tables(model, args) if method != "modal" else None
    kw = {"method": method, "n_modes": args.modes, "load_torque_n_m": torque}
    if tables is not None:
        kw.update(mesh_tables=tables, tooth_errors=args.instance_seed is not None, mesh_orders=args.mesh_orders)
    elif method == "modal":
        kw.update(parametric=False)
    res = forced_response(model, rpm * RPM_TO_RAD_S, args.excitation, convergence=tables is not None, **kw)
    peaks = response_peaks(model, res) if len(rpm) >= 3 else ()
    force = res.mesh_force_amplitude_n()
    gears = {b.name: {k: v.tolist() for k, v in gear_amplitudes_m(model, res, b.name).items()}
             for b in model.config.rigid_bodies}
    orbits = ()
    if args.orbits is not None:
        one = forced_response(model, [args.orbits * RPM_TO_RAD_S], args.excitation, **kw)
        orbits = tuple(orbit(model, one, g.name, 0) for g in model.config.gears)
    load = _load_statement(args, torque, tables, res)
    if args.json:
        out = {"speeds_rpm": rpm.tolist(), "excitation": args.excitation, "method": method,
               "amplitudes": "0-peak", "load_torque_n_m": torque, "load": load,
               "harmonics": list(res.harmonic_names),
               "mesh_force_n": {m: force[:, k].tolist() for k, m in enumerate(res.mesh_names)},
               "gear_amplitude_m": gears, "lines": _lines_json(model, res),
               "peaks": [_peak_json(p) for p in peaks]}
        if res.convergence is not None:
            out["line_set_change"] = res.convergence
        if orbits:
            out["orbits"] = {o.body: {"rpm": args.orbits, "time_s": o.time_s.tolist(), "x_m": o.x_m.tolist(),
                                      "y_m": o.y_m.tolist()} for o in orbits}
        emit_json(out)
    else:
        names = res.harmonic_names
        shown = ", ".join(names[:12]) + (f", ... ({len(names)} lines)" if len(names) > 12 else "")
        print(f"{model.config.name}: {args.excitation} response, {len(rpm)} speeds {rpm[0]:g}..{rpm[-1]:g} rpm, "
              f"method {method}, harmonics: {shown or 'none'} (amplitudes 0-peak)")
        print(f"  {load}")
        for k, m in enumerate(res.mesh_names):
            i = int(np.argmax(force[:, k])) if len(rpm) else 0
            print(f"  {m}: max dynamic mesh force {force[i, k]:.4g} N at {rpm[i]:.0f} rpm")
        for label, amplitude, p in _peak_lines(peaks):
            print(f"  peak {label} at {p.rpm:8.0f} rpm: {amplitude}, {p.harmonic} at "
                  f"{p.excitation_hz:.1f} Hz -> mode {p.mode_index + 1} ({p.frequency_hz:.1f} Hz)")
        for o in orbits:
            print(f"  orbit {o.body} at {args.orbits:g} rpm: x {np.ptp(o.x_m):.3g} m, y {np.ptp(o.y_m):.3g} m "
                  "peak-to-peak")
    if args.plot:
        from gear_rig.plots.response import response_figure
        parts = {}
        if args.excitation == "both":
            for ex in ("unbalance", "te"):
                parts[ex] = forced_response(model, rpm * RPM_TO_RAD_S, ex, **kw)
        save_figure(response_figure(model, res, parts, orbits), args.plot)
    return 0


def _load_statement(args, torque: float, tables, res) -> str:
    """One line that says what loads the response: the torque (stated when it is the default), the teeth."""
    if args.excitation == "unbalance":
        text = "unbalance and eccentricity only (no load torque, no transmission error)"
    else:
        given = "--torque" if args.torque is not None else "the default; --torque N_M to change"
        text = f"load torque {torque:g} N m ({given})"
        if tables is not None:
            text += ("; ideal teeth: no ISO 1328 tooth errors (--instance-seed N adds gearbox N's, the engine's "
                     "draw)" if args.instance_seed is None else
                     f"; the ISO 1328 tooth errors of gearbox {args.instance_seed} (--instance-seed)")
    if res.parametric:
        change = f", lines changed by {res.convergence:.2g} of the largest with a wider set" \
            if res.convergence is not None else ""
        text += f"; time-varying meshes by harmonic balance{change}"
    return text
