"""Steady-state response of a rig whose contact meshes vary periodically: the lines of the harmonic balance.

`periodic_response` is `gear_rig.analysis.response.forced_response` for rigs with parametric meshes (contact meshes
whose stiffness follows the tooth pairs, `tooth_stiffness: potential_energy`): instead of a linearised loaded
transmission error it solves the parametrically excited steady state by harmonic balance
(`gear_rig.analysis.harmonic_balance`), with:
- each parametric mesh's summed pair stiffness K(theta) and tooth-error force E(theta) = sum k_l e_l over its
  hunting period, from its tables (`tables`: objects like the engine's MeshTables, duck-typed: `pair_values(theta)`,
  `period`, `phase_rate`, `phase_offset`, `mesh`, `stiffness_n_per_m`, `damping_n_s_per_m`; the engine's own
  when the caller passes them, so its tooth errors are the engine's instance; else the ideal pair from the model,
  `ideal_tables`), Fourier lines over the hunting period (the engine's mesh phase theta = rate x input angle +
  offset, in base pitches);
- the load torque as a static line: T at the load shaft's last node and the balancing torque at the input shaft's
  node 0 (the engine's ideal-drive convention, gear_rig/engine/core/reduction.py), so the mean mesh force and its
  product with the stiffness fluctuation (the loaded transmission error, exactly, not to first order) come out;
- unbalance, eccentricity and geometric TE harmonics as in the time-invariant solve (`harmonic_loads`).
All lines are multiples n of one fundamental w0 = |Omega| / N, N the input revolutions after which every shaft and
every mesh's tooth pairing repeat (6 on the default rig: shaft3 turns once, mesh34's 63-pair hunting period ends).
The line set: the forcing lines, closed `hops` times under the stiffness lines of every mesh, up to `mesh_orders` x
the highest mesh frequency; `convergence` re-solves the fastest speed with one more hop and 1.5x the frequency
range and reports the largest change of a mesh-force line (relative to the largest line).
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

from gear_rig.analysis import ritz
from gear_rig.analysis.harmonic_balance import DirectReceptance, MeshModulation, RitzReceptance, solve_periodic
from gear_rig.errors import ConfigError
from gear_rig.model.excitation import HarmonicLoad, harmonic_loads, load_shaft, mesh_input_matrices
from gear_rig.model.rigid import elastic_modes

MESH_ORDERS = 8           # lines up to this x the highest mesh frequency
HOPS = 1                  # the forcing lines closed this many times under the meshes' stiffness lines
CUTOFF_FACTOR = 1.5       # the Ritz basis keeps the modes below this x the highest line (static vectors beyond)
SECOND_ORDER = False      # the Ritz basis without its second-order vectors (measured accuracy in the tests)
IDEAL_POINTS_PER_PITCH = 256   # the ideal pair's stiffness table (linear between its points, as the engine's 64)
_RATIO_DENOMINATOR = 100000
MAX_PHASORS = 40_000_000   # displacement phasors a response keeps (640 MB)


def parametric_meshes(model) -> tuple[int, ...]:
    """Indices of the meshes whose stiffness varies with the tooth pairs (contact, potential-energy stiffness)."""
    return tuple(k for k, m in enumerate(model.train.meshes)
                 if model.config.meshes[m.index].mesh_model == "contact"
                 and model.config.meshes[m.index].tooth_stiffness == "potential_energy")


class IdealMeshTables:
    """The ideal pair's mesh stiffness of mesh k as tables like the engine's (no tooth errors, one pitch period),
    scaled to the rig's mesh stiffness, with the engine's mesh phase (gear_rig.model.gears.pair.mesh_phase)."""

    def __init__(self, model, k: int, points: int = IDEAL_POINTS_PER_PITCH):
        from gear_rig.model.gears.pair import material_of, mesh_phase, pair_of
        from gear_rig.model.gears.stiffness import mesh_stiffness_n_per_m
        mesh = model.train.meshes[k]
        cfg = model.config
        pair = pair_of(cfg, mesh.driving_gear, mesh.driven_gear)
        self.mesh, self.period = k, 1
        self.stiffness_n_per_m, self.damping_n_s_per_m = mesh.stiffness_n_per_m, mesh.damping_n_s_per_m
        self.phase_rate, self.phase_offset, _ = mesh_phase(model, k)
        self._pair, self._material = pair, material_of(cfg, cfg.gear(mesh.driving_gear))
        self.points_per_pitch = points
        grid = np.arange(points + 1) / points
        k = mesh_stiffness_n_per_m(pair, grid, material=self._material).k_n_per_m
        k[-1] = k[0]
        trapezoid = 0.5 * (k[:-1] + k[1:]).mean()               # the mean of the linear interpolant
        self._grid, self._k = grid, k * (mesh.stiffness_n_per_m / trapezoid)

    def pair_values(self, theta):
        theta = np.atleast_1d(np.asarray(theta, dtype=float))
        return np.interp(np.mod(theta, 1.0), self._grid, self._k)[:, None], np.zeros((len(theta), 1))


def ideal_tables(model) -> list:
    return [IdealMeshTables(model, k) for k in parametric_meshes(model)]


def _fraction(x: float) -> Fraction:
    return Fraction(x).limit_denominator(_RATIO_DENOMINATOR)


def _lcm(values: list[Fraction]) -> Fraction:
    num, den = 1, 0
    for v in values:
        num = math.lcm(num, v.numerator)
        den = math.gcd(den, v.denominator)
    return Fraction(num, den)


def fundamental_revolutions(model, tables) -> Fraction:
    """N: input revolutions after which every shaft and every table's tooth pairing repeat."""
    periods = [1 / abs(_fraction(r)) for r in model.train.speed_ratio.values()]
    for t in tables:
        periods.append(Fraction(int(t.period)) / abs(_fraction(2 * math.pi * t.phase_rate)))
    return _lcm(periods)


def _order(ratio: float, n_rev: Fraction) -> int:
    """The line order n of an input-order frequency ratio (n / N = ratio exactly)."""
    n = _fraction(ratio) * n_rev
    if n.denominator != 1:
        raise ValueError(f"frequency ratio {ratio!r} is not a multiple of the fundamental 1 / {n_rev}")
    return int(n)


def _piecewise_linear_lines(f_quarter, period: float, count: int, m: np.ndarray) -> np.ndarray:
    """Exact Fourier coefficients c_m (f = sum c_m e^{i 2 pi m theta / period}) of a function linear on each of
    `count` equal segments of [0, period) (jumps between segments allowed), given its values at the first and third
    quarter of every segment: the DFT of the segments' end values and slopes times the analytic segment integrals."""
    h = period / count
    fq1, fq3 = f_quarter
    left, right = 1.5 * fq1 - 0.5 * fq3, 1.5 * fq3 - 0.5 * fq1          # the segment's end values (exact: linear)
    slope = (right - left) / h
    DL, DS = np.fft.fft(left), np.fft.fft(slope)                        # sum_j x_j e^{-i 2 pi m j / count}
    idx = np.mod(m, count)
    kap = 2 * np.pi * m / period
    with np.errstate(divide="ignore", invalid="ignore"):
        e = np.exp(-1j * kap * h)
        A = np.where(m == 0, h, (1 - e) / (1j * kap))                    # int_0^h e^{-i k u} du
        B = np.where(m == 0, h * h / 2, e * (1j * h / kap + 1 / kap**2) - 1 / kap**2)   # int_0^h u e^{-i k u} du
    return (A * DL[idx] + B * DS[idx]) / period


def modulation(table, n_rev: Fraction, direction: float, n_max: int, errors: bool = True) -> MeshModulation:
    """The Fourier lines (global orders up to n_max) of K(theta) - k_m and E(theta) over the table's period.

    The table (the engine's, or `IdealMeshTables`) is linear between its grid points (points_per_pitch a pitch), so
    its lines are computed exactly, jumps (a spur pair entering contact) included (a DFT of samples is biased by a
    jump: 4e-4 of k_m in the mean of the spur rig's stiffness at 512 samples a pitch)."""
    P = int(table.period)
    n_k = abs(_fraction(2 * math.pi * table.phase_rate)) * n_rev / P
    if n_k.denominator != 1:
        raise ValueError("the mesh's period is not a multiple of the fundamental")
    n_k = int(n_k)
    count = P * int(table.points_per_pitch)
    h = P / count
    start = np.arange(count) * h
    quarters = []
    for q in (0.25, 0.75):
        k, e = table.pair_values(start + q * h)
        quarters.append((k.sum(axis=1) - table.stiffness_n_per_m, (k * e).sum(axis=1) if errors else None))
    M = max(0, n_max // n_k)
    m = np.arange(-M, M + 1)
    cK = _piecewise_linear_lines((quarters[0][0], quarters[1][0]), P, count, m)
    cE = (_piecewise_linear_lines((quarters[0][1], quarters[1][1]), P, count, m) if errors
          else np.zeros(len(m), dtype=complex))
    phase = np.exp(2j * np.pi * m * table.phase_offset / P)
    sign = int(math.copysign(1, table.phase_rate * direction))
    return MeshModulation(m * n_k * sign, cK * phase, cE * phase, table.stiffness_n_per_m, table.damping_n_s_per_m)


def line_set(forcing: set[int], offsets: set[int], hops: int, n_max: int) -> np.ndarray:
    """The forcing orders closed `hops` times under the offsets, |n| <= n_max, both signs, sorted."""
    lines = {n for n in forcing if abs(n) <= n_max} | {-n for n in forcing if abs(n) <= n_max}
    frontier = set(lines)
    for _ in range(hops):
        new = {n + d for n in frontier for d in offsets if abs(n + d) <= n_max} - lines
        lines |= new
        frontier = new
    return np.array(sorted(lines), dtype=np.int64)


def torque_shape(model) -> np.ndarray:
    """The balanced load-torque vector per N m, the engine core reduction.py's: |r_load| on the motor's
    DOF (the drive's motor inertia, else theta_z of the input shaft's node 0) and -sign(r_load) on the load's (the
    drive's load inertia, else theta_z of the load shaft's last node); times the input speed's sign."""
    f = np.zeros(model.n_dof)
    s_load = load_shaft(model)
    r = model.train.speed_ratio[s_load]
    dofs = model.dofs
    motor, load = model.drive_dof("motor"), model.drive_dof("load")
    if motor is None:
        motor = dofs.index(model.config.drive.shaft, 0, "theta_z")
    if load is None:
        load = dofs.index(s_load, model.config.shaft(s_load).n_nodes - 1, "theta_z")
    f[motor] += abs(r)
    f[load] -= math.copysign(1.0, r)
    return f


def _names(model, orders: np.ndarray, n_rev: Fraction, loads: tuple[HarmonicLoad, ...]) -> tuple[str, ...]:
    """A name per positive line: an excitation harmonic's, a mesh harmonic 'mesh12 x2', a shaft order
    'shaft2 3x', else the input-shaft order '22.5x'."""
    known = {}
    for h in loads:
        known.setdefault(_order(h.frequency_ratio, n_rev), h.name)
    for m in model.train.meshes:
        gmf = _order(m.driving_teeth * abs(model.train.speed_ratio[model.config.gear(m.driving_gear).shaft]), n_rev)
        for j in range(1, int(max(orders, default=0) // gmf) + 1):
            known.setdefault(j * gmf, f"{m.name} x{j}")
    for shaft, r in model.train.speed_ratio.items():
        base = _order(abs(r), n_rev)
        for j in range(1, int(max(orders, default=0) // base) + 1):
            known.setdefault(j * base, f"{shaft} {j}x")
    return tuple(known.get(int(n), f"{float(Fraction(int(n)) / n_rev):.6g}x") for n in orders)


def periodic_response(model, speeds: np.ndarray, excitation: str, load_torque_n_m: float, method: str,
                      prescribed: bool, mesh_eccentricity: bool = True, tables: list | None = None,
                      tooth_errors: bool = True, mesh_orders: int = MESH_ORDERS, hops: int = HOPS,
                      convergence: bool = False):
    """ForcedResponse-like pieces of the harmonic balance at each speed (module docstring):
    (orders, n_rev, names, loads, displacement [S, H, n_dof], tooth force [S, H, n_mesh], convergence or None),
    one-sided phasors of the positive lines (signal Re(X e^{i w t}), w = order / N |Omega|)."""
    tables = ideal_tables(model) if tables is None else list(tables)
    by_mesh = {int(t.mesh): t for t in tables}
    direction = float(np.sign(speeds[0]))
    n_rev = fundamental_revolutions(model, tables)
    parametric = frozenset(by_mesh)
    loads = harmonic_loads(model, excitation, load_torque_n_m, direction, mesh_eccentricity, parametric=parametric)
    gmf_max = max((m.driving_teeth * abs(model.train.speed_ratio[model.config.gear(m.driving_gear).shaft])
                   for m in model.train.meshes), default=1.0)
    pieces = _solve_speeds(model, speeds, excitation, load_torque_n_m, method, prescribed, tables, by_mesh, n_rev,
                           loads, tooth_errors, int(math.ceil(mesh_orders * gmf_max * n_rev)), hops, direction)
    orders, X, Fm = pieces
    change = None
    if convergence and len(orders):
        fast = int(np.argmax(np.abs(speeds)))
        wide, Xw, Fw = _solve_speeds(model, speeds[fast:fast + 1], excitation, load_torque_n_m, method, prescribed,
                                     tables, by_mesh, n_rev, loads, tooth_errors,
                                     int(math.ceil(1.5 * mesh_orders * gmf_max * n_rev)), hops + 1, direction)
        common = np.isin(wide, orders)
        top = np.abs(Fw[0]).max() or 1.0
        change = float(np.abs(Fw[0][common] - Fm[fast]).max() / top)
    return orders, n_rev, _names(model, orders, n_rev, loads), loads, X, Fm, change


def _solve_speeds(model, speeds, excitation, load_torque_n_m, method, prescribed, tables, by_mesh, n_rev, loads,
                  tooth_errors, n_max, hops, direction):
    nm = len(model.train.meshes)
    mods = [modulation(by_mesh[k], n_rev, direction, n_max, errors=tooth_errors and excitation != "unbalance")
            if k in by_mesh else None for k in range(nm)]
    Bk, Bc = mesh_input_matrices(model)
    torque = torque_shape(model) * load_torque_n_m * direction if excitation != "unbalance" else None
    forcing = {_order(h.frequency_ratio, n_rev) for h in loads}
    if torque is not None and np.any(torque):
        forcing.add(0)
    offsets = set()
    for mod in mods:
        if mod is None:
            continue
        top = np.abs(mod.stiffness).max(initial=0.0)
        offsets |= {int(n) for n, c in zip(mod.orders, mod.stiffness, strict=True) if n and abs(c) > 1e-12 * top}
        etop = np.abs(mod.error_force).max(initial=0.0)
        forcing |= {int(n) for n, c in zip(mod.orders, mod.error_force, strict=True) if etop and abs(c) > 0}
    lines = line_set(forcing, offsets, hops, n_max)
    pos = np.flatnonzero(lines > 0)
    size = len(speeds) * len(pos) * model.n_dof
    if size > MAX_PHASORS:
        raise ConfigError(f"the harmonic balance would keep {len(speeds)} speeds x {len(pos)} lines x {model.n_dof} "
                          f"DOF = {size:.3g} phasors ({16 * size / 1e9:.1f} GB), more than {MAX_PHASORS:.0e}: "
                          f"fewer speeds or fewer mesh orders (the tooth errors put a line at every order)")
    where = {int(n): i for i, n in enumerate(lines)}
    shapes = [np.asarray(model.mesh_vectors).T]
    for h in loads:
        shapes.append(np.column_stack([Bk @ h.delta, Bc @ h.delta_c, h.unbalance_shape]))
    if torque is not None:
        shapes.append(torque[:, None])
    shapes = np.hstack(shapes)
    spec = ritz.spectrum(model) if method == "reduced" else None
    elastic = elastic_modes(model)[1] if method == "direct" else None
    X = np.zeros((len(speeds), len(pos), model.n_dof), dtype=complex)
    Fm = np.zeros((len(speeds), len(pos), nm), dtype=complex)
    km = np.array([m.stiffness_n_per_m for m in model.train.meshes])
    cm = np.array([m.damping_n_s_per_m for m in model.train.meshes])
    for s, om in enumerate(speeds):
        w0 = abs(float(om)) / float(n_rev)
        F = np.zeros((len(lines), model.n_dof), dtype=complex)
        D, Dc = np.zeros((len(lines), nm), dtype=complex), np.zeros((len(lines), nm), dtype=complex)
        for h in loads:
            n = _order(h.frequency_ratio, n_rev)
            if n not in where:
                continue
            w = h.frequency_ratio * abs(om)
            f = Bk @ h.delta + 1j * w * (Bc @ h.delta_c) + om**2 * h.unbalance_shape
            F[where[n]] += f / 2
            F[where[-n]] += np.conj(f) / 2
            D[where[n]] += h.delta / 2
            D[where[-n]] += np.conj(h.delta) / 2
            Dc[where[n]] += h.delta_c / 2
            Dc[where[-n]] += np.conj(h.delta_c) / 2
        if torque is not None and 0 in where:
            F[where[0]] += torque
        if method == "direct":
            rec = DirectReceptance(model, float(om), elastic, prescribed)
        else:
            rec = RitzReceptance(model, spec, float(om), shapes, float(np.abs(lines).max() * w0), prescribed,
                                 second_order=SECOND_ORDER, cutoff_factor=CUTOFF_FACTOR)
        sol = solve_periodic(rec, lines, w0, F, model.mesh_vectors, mods, D)
        force = sol.tooth_force
        p = sol.displacement @ np.asarray(model.mesh_vectors).T
        linear = (km[None] * (p - D) + 1j * sol.frequencies_rad_s[:, None] * cm[None] * (p - Dc))
        for k in range(nm):
            if mods[k] is None:
                force[:, k] = linear[:, k]
        X[s] = 2.0 * sol.displacement[pos]
        Fm[s] = 2.0 * force[pos]
    return lines[pos], X, Fm
