"""The per-sample kernel of a healthy bearing's emission (gear_rig/engine/bearings/emission.py has the model):
each element's Hertzian load from the ring approach, the races' waviness and the element's diameter deviation,
summed into the force on the shaft, plus the roughness force. Compiled by numba (`gear_rig.engine.base.jit`); plain
Python loops with the same arithmetic without it.

The element sum (the deterministic force and the roughness force's covariance) is evaluated exactly at anchor
samples, every M-th sample of the run (absolute index k = 0 mod M; M = E_STRIDE, from the sample rate so that the
anchors come at about ANCHOR_RATE_HZ of emission.py), at the shaft angle the anchor M samples later will have at the
present speed, and interpolated linearly between consecutive anchors; the roughness is drawn every sample, through
filters whose coefficients follow the surface speed at the anchors (the speed changes little over M samples, and
three exponentials per sample and bearing were a fifth of the emission's cost once the drive's speed varies). So any
cut of a run into blocks gives the same samples, and above ~25 kHz the cost does not grow with the sample rate.
"""

from __future__ import annotations

import math

from gear_rig.engine.base.jit import njit

# parameter vector
(E_Z, E_FTF, E_KN, E_EXP, E_CLEAR, E_DELTA, E_COS_L, E_SIN_L, E_FREF_X, E_FREF_Y, E_SIGMA, E_CORR, E_CONTACT,
 E_SURFACE, E_FS, E_COS_A, E_WMAX, E_STRIDE) = range(18)
N_PARAMS = 18
# carried state: the last angle and the cage angle at it, the roughness filters, the sample index, the two
# anchors' values (force x, y; covariance xx, xy, yy) at the previous and the next anchor, and the roughness
# filters' coefficients (r1, g1, r2) set at the last anchor
(ES_ANGLE, ES_CAGE, ES_XI1X, ES_XI1Y, ES_XI2X, ES_XI2Y, ES_INDEX, ES_A0, ES_A1, ES_R1, ES_G1, ES_R2) = (
    0, 1, 2, 3, 4, 5, 6, 7, 12, 17, 18, 19)
N_ESTATE = 20


@njit(refcount=False)
def _lookup(table, x):
    """Linear interpolation of a periodic table at position x in [0, len) (table units)."""
    i = int(x)
    j = i + 1
    if j >= table.shape[0]:
        j = 0
        if i >= table.shape[0]:
            i = 0
    f = x - i
    return table[i] + (table[j] - table[i]) * f


@njit(refcount=False)
def element_sum(p, cage, shaft, cz, sz, outer, inner, element, res):
    """res[0:5] = (sum_j Q_j cos psi_j, sum_j Q_j sin psi_j, sum_j k_j^2 cos^2, sum k_j^2 cos sin, sum k_j^2 sin^2)
    of the elements at cage angle `cage` and shaft angle `shaft` (rad); k_j = n Q_j / delta_j."""
    z = int(p[E_Z])
    kn = p[E_KN]
    ex = p[E_EXP]
    clear = p[E_CLEAR]
    delta = p[E_DELTA]
    cl = p[E_COS_L]
    sl = p[E_SIN_L]
    ca = p[E_COS_A]
    wmax = p[E_WMAX]
    nt = outer.shape[0]
    two_pi = 2.0 * math.pi
    unit = nt / two_pi
    pitch = nt / z
    c0 = math.cos(cage)
    s0 = math.sin(cage)
    xo = cage * unit
    xo -= nt * math.floor(xo / nt)
    xi = (cage - shaft) * unit
    xi -= nt * math.floor(xi / nt)
    fx = 0.0
    fy = 0.0
    sxx = 0.0
    sxy = 0.0
    syy = 0.0
    for j in range(z):
        cj = c0 * cz[j] - s0 * sz[j]
        sj = s0 * cz[j] + c0 * sz[j]
        approach = (delta * (cj * cl + sj * sl) - clear) * ca + element[j]
        if approach <= -wmax:       # out of the load zone whatever the races' waviness
            continue
        po = xo + j * pitch
        if po >= nt:
            po -= nt
        pi_ = xi + j * pitch
        if pi_ >= nt:
            pi_ -= nt
        approach += _lookup(outer, po) + _lookup(inner, pi_)
        if approach > 0.0:
            if ex == 1.5:
                q = kn * approach * math.sqrt(approach)
            else:
                q = kn * approach ** ex
            fx += q * cj
            fy += q * sj
            kc = ex * q / approach
            kc2 = kc * kc
            sxx += kc2 * cj * cj
            sxy += kc2 * cj * sj
            syy += kc2 * sj * sj
    res[0] = fx
    res[1] = fy
    res[2] = sxx
    res[3] = sxy
    res[4] = syy


@njit(refcount=False)
def emission_scan_all(angles, speeds, shaft_of, P, CZ, SZ, OUTER, INNER, ELEMENT, noise, STATE, work, out):
    """All bearings of a block in one call: bearing b on shaft column shaft_of[b] of angles / speeds [n, shafts],
    its parameters P[b], cos / sin CZ[b], SZ[b], tables OUTER[b], INNER[b], ELEMENT[b] (padded to the largest Z),
    noise[:, 2b:2b+2], state STATE[b]; out[:, 2b:2b+2] = its force on the shaft (N)."""
    for b in range(P.shape[0]):
        s = shaft_of[b]
        emission_scan(angles[:, s], speeds[:, s], P[b], CZ[b], SZ[b], OUTER[b], INNER[b], ELEMENT[b],
                      noise[:, 2 * b:2 * b + 2], STATE[b], work, out[:, 2 * b:2 * b + 2])


@njit(refcount=False)
def emission_scan(angle, speed, p, cz, sz, outer, inner, element, noise, state, work, out):
    """Force on the shaft out[k] = (Fx, Fy) (N) of one healthy bearing over one block (module docstring of
    emission.py). angle, speed: the shaft's angle (rad) and speed (rad/s) per sample; p: parameters (E_*); cz, sz:
    cos, sin of 2 pi j / Z; outer, inner: the races' waviness tables (m); element: diameter deviations (m);
    noise[k, 2]: standard normal draws; state (ES_*) carried in place; work: 5 floats of scratch."""
    n = angle.shape[0]
    ftf = p[E_FTF]
    frx = p[E_FREF_X]
    fry = p[E_FREF_Y]
    sigma = p[E_SIGMA]
    corr = p[E_CORR]
    contact = p[E_CONTACT]
    surface = p[E_SURFACE]
    fs = p[E_FS]
    m = int(p[E_STRIDE])
    last = state[ES_ANGLE]
    cage = state[ES_CAGE]
    xi1x = state[ES_XI1X]
    xi1y = state[ES_XI1Y]
    xi2x = state[ES_XI2X]
    xi2y = state[ES_XI2Y]
    index = int(state[ES_INDEX])
    two_pi = 2.0 * math.pi
    r1 = state[ES_R1]
    g1 = state[ES_G1]
    r2 = state[ES_R2]
    for k in range(n):
        a = angle[k]
        d = a - last
        if d > math.pi or d < -math.pi:
            d -= two_pi * math.floor((d + math.pi) / two_pi)
        last = a
        cage += ftf * d
        if cage >= two_pi or cage < 0.0:
            cage -= two_pi * math.floor(cage / two_pi)
        phase = index % m
        if phase == 0:            # a new anchor, m samples ahead at the present speed
            for i in range(5):
                state[ES_A0 + i] = state[ES_A1 + i]
            ahead = speed[k] * (m / fs)
            element_sum(p, cage + ftf * ahead, a + ahead, cz, sz, outer, inner, element, work)
            for i in range(5):
                state[ES_A1 + i] = work[i]
            if index == 0:        # the run's first sample: no earlier anchor
                element_sum(p, cage, a, cz, sz, outer, inner, element, work)
                for i in range(5):
                    state[ES_A0 + i] = work[i]
            # roughness: an exponential-correlation profile (correlation length corr) rolled over at the contacts'
            # surface speed v, then averaged over the contact (a first-order low-pass of corner v / (4 contact))
            v = abs(speed[k]) * surface
            r1 = math.exp(-v / (corr * fs))
            g1 = math.sqrt(max(1.0 - r1 * r1, 0.0))
            r2 = math.exp(-v / (4.0 * contact * fs))
        t = phase / m
        fx = state[ES_A0] + t * (state[ES_A1] - state[ES_A0])
        fy = state[ES_A0 + 1] + t * (state[ES_A1 + 1] - state[ES_A0 + 1])
        sxx = state[ES_A0 + 2] + t * (state[ES_A1 + 2] - state[ES_A0 + 2])
        sxy = state[ES_A0 + 3] + t * (state[ES_A1 + 3] - state[ES_A0 + 3])
        syy = state[ES_A0 + 4] + t * (state[ES_A1 + 4] - state[ES_A0 + 4])
        index += 1
        xi1x = r1 * xi1x + g1 * noise[k, 0]
        xi1y = r1 * xi1y + g1 * noise[k, 1]
        xi2x = r2 * xi2x + (1.0 - r2) * xi1x
        xi2y = r2 * xi2y + (1.0 - r2) * xi1y
        l11 = math.sqrt(max(sxx, 0.0))
        l21 = sxy / l11 if l11 > 0.0 else 0.0
        l22 = math.sqrt(max(syy - l21 * l21, 0.0))
        out[k, 0] = frx - fx + sigma * l11 * xi2x
        out[k, 1] = fry - fy + sigma * (l21 * xi2x + l22 * xi2y)
    state[ES_ANGLE] = last
    state[ES_CAGE] = cage
    state[ES_XI1X] = xi1x
    state[ES_XI1Y] = xi1y
    state[ES_XI2X] = xi2x
    state[ES_XI2Y] = xi2y
    state[ES_INDEX] = index
    state[ES_R1] = r1
    state[ES_G1] = g1
    state[ES_R2] = r2
