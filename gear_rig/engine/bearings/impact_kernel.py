"""The per-sample kernel of a localized bearing defect (`defect_scan`): impacts by the defect's phase with random slip,
each a pulse of the element's load loss into the spall, into the force on the shaft (model: gear_rig/engine/bearings/
defects.py). Compiled by numba (`gear_rig.engine.base.jit`); plain Python with the same arithmetic without it."""

from __future__ import annotations

import math

from gear_rig.engine.base.jit import njit

# parameter vector of the kernel
(P_KIND, P_RATE, P_FTF, P_ANGLE, P_H_OUT, P_H_IN, P_TRANSIT, P_KN, P_EXP, P_SLIP, P_FS, P_MIN_W,
 P_MAX_T, P_EXIT, P_WANDER, P_WANDER_RHO, P_BAND) = range(17)
N_PARAMS = 17
# carried state of the kernel
S_ANGLE, S_SPEED, S_REMAINING, S_CAGE, S_COUNT, S_USED, S_EVENTS, S_SHORT, S_DIR, S_OFFSET = range(10)
N_STATE = 10
# event record columns: impact time (samples from the block start), dQ (N), direction (rad), Q (N), T (s)
E_TIME, E_DQ, E_DIR, E_Q, E_T = range(5)


@njit
def load_loss(q, h, kn, ex):
    if q <= 0.0:
        return 0.0
    rest = (q / kn) ** (1.0 / ex) - h
    if rest <= 0.0:
        return q
    return q - kn * rest ** ex


@njit
def pulse_integral(u, width, exit_width):
    """int_0^u s(t) dt for 0 <= u <= width of the unit pulse s: a half-cosine rise 0 -> 1 over the entry
    te = width - tx (the element de-stresses into the spall) and a half-cosine fall 1 -> 0 over the exit
    tx = min(exit_width, width / 2) (it is re-stressed at the exit edge); its integral is width / 2."""
    tx = min(exit_width, 0.5 * width)
    te = width - tx
    if u <= te:
        return 0.5 * (u - te / math.pi * math.sin(math.pi * u / te))
    v = u - te
    return 0.5 * te + 0.5 * (v + tx / math.pi * math.sin(math.pi * v / tx))


@njit
def defect_scan(angle, speed, p, q_max, eps, load_dir, defect_dir, jitter, state, tail, out, ev):
    """Force on the shaft out[k] = (Fx, Fy) (N) of one defect for the samples of one block (module docstring).

    angle[k] (rad, wrapped or not; consecutive samples less than pi apart), speed[k] (rad/s, signed), p: the
    parameter vector (P_*), q_max (N), eps, load_dir (rad), defect_dir: the outer-race defect's direction (rad);
    jitter: unused standard-normal draws, enough for the block (per impact: the ball's track offset's draw first
    when P_WANDER > 0, then the slip's); state (S_*), tail[L, 2] (pulse samples past the
    block's end, L > the longest pulse + 2) carried in place; ev[i] = event record (E_*) of the block's impacts,
    as many as fit (S_EVENTS counts them all)."""
    n = angle.shape[0]
    ntail = tail.shape[0]
    for k in range(n):
        out[k, 0] = 0.0
        out[k, 1] = 0.0
    for j in range(min(n, ntail)):
        out[j, 0] = tail[j, 0]
        out[j, 1] = tail[j, 1]
    for j in range(ntail):
        if j + n < ntail:
            tail[j, 0] = tail[j + n, 0]
            tail[j, 1] = tail[j + n, 1]
        else:
            tail[j, 0] = 0.0
            tail[j, 1] = 0.0
    kind = int(p[P_KIND])
    rate = p[P_RATE]
    ftf = p[P_FTF]
    theta = p[P_ANGLE]
    h_out = p[P_H_OUT]
    h_in = p[P_H_IN]
    transit = p[P_TRANSIT]
    kn = p[P_KN]
    ex = p[P_EXP]
    slip = p[P_SLIP]
    fs = p[P_FS]
    min_w = p[P_MIN_W]
    max_t = p[P_MAX_T]
    exit_w = p[P_EXIT]
    wander = p[P_WANDER]
    rho = p[P_WANDER_RHO]
    band = p[P_BAND]
    innovation = math.sqrt(max(1.0 - rho * rho, 0.0))
    offset = state[S_OFFSET]
    last = state[S_ANGLE]
    last_w = state[S_SPEED]
    rem = state[S_REMAINING]
    cage = state[S_CAGE]
    count = int(state[S_COUNT])
    used = int(state[S_USED])
    nev = int(state[S_EVENTS])
    short = int(state[S_SHORT])
    sdir = state[S_DIR]
    nj = jitter.shape[0]
    two_pi = 2.0 * math.pi
    for k in range(n):
        a = angle[k]
        w = speed[k]
        d = a - last
        d -= two_pi * math.floor((d + math.pi) / two_pi)
        sg = sdir
        if d > 0.0:
            sg = 1.0
        elif d < 0.0:
            sg = -1.0
        if sg != sdir:          # a reversal: the next impact is the one just passed, (1 - rem) back
            rem = 1.0 - rem
            if rem <= 1e-12:
                rem = 1e-12
            sdir = sg
        trav = rate * abs(d)
        pos = rem
        while pos <= trav:
            f = pos / trav
            tau = k - 1.0 + f
            if kind == 0:
                beta = defect_dir
            elif kind == 1:
                beta = last + f * d + theta
            elif kind == 2:
                beta = cage + f * ftf * d + theta
            else:
                beta = load_dir
            base = 1.0 - (1.0 - math.cos(beta - load_dir)) / (2.0 * eps)
            q = q_max * base ** ex if base > 0.0 else 0.0
            if kind == 1 or (kind == 2 and count % 2 == 1):
                h = h_in
            else:
                h = h_out
            dq = load_loss(q, h, kn, ex)
            if wander > 0.0:       # a ball defect: its offset from the rolling track wanders with the spin axis
                if used < nj:
                    e = jitter[used]
                else:
                    e = 0.0
                    short += 1
                used += 1
                offset = wander * e if count == 0 else rho * offset + innovation * wander * e
                dq *= max(0.0, 1.0 - abs(offset) / band)
            wi = abs(last_w + f * (w - last_w))
            big_t = max_t if wi * max_t <= transit else transit / wi
            width = big_t * fs
            tr = max(width, min_w)
            amp = dq * width / tr
            if nev < ev.shape[0]:
                ev[nev, 0] = tau
                ev[nev, 1] = dq
                ev[nev, 2] = beta
                ev[nev, 3] = q
                ev[nev, 4] = big_t
            nev += 1
            if amp > 0.0:
                cx = amp * math.cos(beta)
                cy = amp * math.sin(beta)
                s0 = f - 1.0            # pulse start relative to sample k, in (-1, 0]: the same for any block cut
                for jj in range(0, int(math.ceil(s0 + tr)) + 1):
                    lo = max(jj - 1.0 - s0, 0.0)
                    hi = min(jj - s0, tr)
                    if hi <= lo:
                        continue
                    g = pulse_integral(hi, tr, exit_w) - pulse_integral(lo, tr, exit_w)
                    j = k + jj
                    if j < n:
                        out[j, 0] += cx * g
                        out[j, 1] += cy * g
                    else:
                        tail[j - n, 0] += cx * g
                        tail[j - n, 1] += cy * g
            count += 1
            if used < nj:
                e = jitter[used]
            else:
                e = 0.0
                short += 1
            used += 1
            if e > 4.0:
                e = 4.0
            elif e < -4.0:
                e = -4.0
            pos += 1.0 + slip * e
        rem = pos - trav
        cage += ftf * d
        cage -= two_pi * math.floor(cage / two_pi)
        last = a
        last_w = w
    state[S_ANGLE] = last
    state[S_SPEED] = last_w
    state[S_REMAINING] = rem
    state[S_CAGE] = cage
    state[S_COUNT] = count
    state[S_USED] = used
    state[S_EVENTS] = nev
    state[S_SHORT] = short
    state[S_DIR] = sdir
    state[S_OFFSET] = offset
