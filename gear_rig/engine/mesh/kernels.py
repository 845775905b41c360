"""The per-sample kernel of the gear-mesh contact: the engine's diagonal modal scan with the implicit tooth-contact
feedback of every contact mesh. Compiled by numba (see `gear_rig.engine.base.jit`); plain Python with the same
arithmetic without it.

State layout: z = [Re z~_1 .. Re z~_nz, Im z~_1 .. Im z~_nz] (the causal first-order-hold state of
`gear_rig.engine.core.reduction.DiscreteSystem`); a precomputed injection row W[k] = g u_k has the same layout.
Mesh contact (`contact_scan`), per mesh m at sample k (see gear_rig/engine/mesh/contact.py for the model):
  observed  p  = Cobs[2m]   . z + P[k, 2m]   + Dfb[2m]   . dF     (mesh deflection along the line of action, m)
            pd = Cobs[2m+1] . z + P[k, 2m+1] + Dfb[2m+1] . dF     (its rate, m/s)
  tooth pairs l in contact over the path: stiffness k_l and separation e_l (tables over the path coordinate),
  compression d_l = p - delta - e_l; a pair pushes when d_l > 0 (drive flank) or d_l < -b (back flank, backlash b);
  actual force F = sum_active k_l (d_l or d_l + b) + c (K_A / k_m)(pd - ddelta), K_A = sum of active k_l;
  the linear model already applies k_m (p - delta) + c (pd - ddelta), so the feedback input is
  dF = F - k_m (p - delta) - c (pd - ddelta), solved implicitly with the hold's feedthrough Dfb: for a fixed active
  set dF is affine in (p, pd), hence in dF itself; the active set is iterated to a fixed point (Gauss-Seidel over
  meshes), starting from the previous sample's. A mesh is solved again only when its active set changes, so the
  meshes' coupling through Dfb is taken from the sweep in which each last changed (one sweep when none changes):
  enough for the parallel meshes, which share little. Meshes marked coupled (mesh_i[:, 2], a planetary rig's: six
  meshes on one sun and one ring) are swept until neither an active set nor a dF moves (COUPLED_TOL_*), the coupled
  solution; solved once per sweep, the planets' meshes took their neighbours' feedback one sample late, which made
  identical planets answer 10-25 % apart in the order of their index.
"""

from __future__ import annotations

import math

from gear_rig.engine.base.jit import njit

MAX_PAIRS = 12           # tooth pairs in contact at once per mesh (total contact ratio < 11)
MAX_ITERATIONS = 40      # active-set iterations per sample before the last iterate is taken (counted in stats)
COUPLED_TOL_N, COUPLED_TOL_REL = 1e-9, 1e-12   # coupled meshes: the sweeps stop when no dF moves more than this
FRONT = (1 << MAX_PAIRS) - 1           # mask bits of drive-flank pairs
CLAMPED = 1 << (2 * MAX_PAIRS)          # mask bit: the contact would pull, so it carries nothing


@njit(refcount=False)
def _solve_mesh(mask, npairs, kl, el, km, cm, back, rho, p0, pd0, dpp, dvp):
    """dF of one mesh for a fixed active set `mask` (drive-flank bits l, back-flank bits l + MAX_PAIRS): the force
    sum_active k_l (p - e_l [+ b]) + c rho pd minus the linear mesh's k_m p + c pd, with p = p0 + dpp dF,
    pd = pd0 + dvp dF (the hold's feedthrough of the mesh's own feedback); rho: the damper's engagement."""
    ka = 0.0
    ke = 0.0
    for ip in range(npairs):
        if mask & (1 << ip):
            ka += kl[ip]
            ke += kl[ip] * el[ip]
        elif mask & (1 << (ip + MAX_PAIRS)):
            ka += kl[ip]
            ke += kl[ip] * (el[ip] - back)
    alpha = ka - km
    beta = cm * (rho - 1.0)
    return (alpha * p0 - ke + beta * pd0) / (1.0 - alpha * dpp - beta * dvp), ka



@njit(refcount=False)
def _pairs(theta, frac_q, i0, m, eps_q, hunt, t1map, t2map, mapofs, v1, v2, v1ofs, v2ofs, nv2, kofs, ktab,
           e1tab, e2tab, e1ofs, e2ofs, kl, el, pfloor, prow):
    """Stiffness and separation of the tooth pairs of mesh m in contact at phase theta (pitches) into kl, el;
    returns the count. Pair l has path coordinate s = frac + l (grid index i0 + l Q, same weight frac_q).
    pfloor[m], prow[m, l]: the table rows of the pairs at the last floor(theta) (they change once a mesh period)."""
    fl = math.floor(theta)
    q = eps_q[m, 1]
    ifl = int(fl)
    fresh = ifl != pfloor[m]
    pfloor[m] = ifl
    npairs = 0
    g_last = eps_q[m, 2]
    for ip in range(MAX_PAIRS):
        gi = i0 + int(ip * q)
        if gi >= g_last:
            break
        if fresh:
            idx = (ifl - ip) % hunt[m]
            if idx < 0:
                idx += hunt[m]
            t1 = t1map[mapofs[m] + idx]
            t2 = t2map[mapofs[m] + idx]
            prow[m, ip, 0] = kofs[m] + v1[v1ofs[m] + t1] * nv2[m] + v2[v2ofs[m] + t2]
            prow[m, ip, 1] = e1ofs[m] + t1
            prow[m, ip, 2] = e2ofs[m] + t2
        combo = prow[m, ip, 0]
        r1 = prow[m, ip, 1]
        r2 = prow[m, ip, 2]
        w1 = 1.0 - frac_q
        kl[npairs] = ktab[combo, gi] * w1 + ktab[combo, gi + 1] * frac_q
        el[npairs] = (e1tab[r1, gi] * w1 + e1tab[r1, gi + 1] * frac_q
                      + e2tab[r2, gi] * w1 + e2tab[r2, gi + 1] * frac_q)
        npairs += 1
    return npairs



@njit(refcount=False)
def _advance(lam_re, lam_im, wk, gfb, dF, z):
    """z <- lam z + wk + sum_m gfb[m] dF[m] (split layout), one pass over the states for one or two meshes (the same
    sums, in the same order, as the update followed by one pass per mesh, which it is for more meshes)."""
    nz = lam_re.shape[0]
    nm = gfb.shape[0]
    if nm == 2:
        g0 = gfb[0]
        g1 = gfb[1]
        f0 = dF[0]
        f1 = dF[1]
        for j in range(nz):
            a = z[j]
            b = z[nz + j]
            zr = lam_re[j] * a - lam_im[j] * b + wk[j]
            zi = lam_re[j] * b + lam_im[j] * a + wk[nz + j]
            zr += g0[j] * f0
            zi += g0[nz + j] * f0
            zr += g1[j] * f1
            zi += g1[nz + j] * f1
            z[j] = zr
            z[nz + j] = zi
    elif nm == 1:
        g0 = gfb[0]
        f0 = dF[0]
        for j in range(nz):
            a = z[j]
            b = z[nz + j]
            zr = lam_re[j] * a - lam_im[j] * b + wk[j]
            zi = lam_re[j] * b + lam_im[j] * a + wk[nz + j]
            zr += g0[j] * f0
            zi += g0[nz + j] * f0
            z[j] = zr
            z[nz + j] = zi
    else:
        for j in range(nz):
            a = z[j]
            b = z[nz + j]
            z[j] = lam_re[j] * a - lam_im[j] * b + wk[j]
            z[nz + j] = lam_re[j] * b + lam_im[j] * a + wk[nz + j]
        for m in range(nm):
            g = gfb[m]
            f = dF[m]
            for j in range(2 * nz):
                z[j] += g[j] * f



@njit(refcount=False)
def contact_scan(lam_re, lam_im, W, P, cobs, dfb, gfb, theta, delta, ddelta, mesh_f, mesh_i, eps_q, hunt,
                 t1map, t2map, mapofs, v1, v2, v1ofs, v2ofs, nv2, kofs, ktab, e1tab, e2tab, e1ofs, e2ofs,
                 z, dF, active, X, dFout, Fout, stats, obs, kl, el, npair, pfloor, prow):
    """The scan with the implicit mesh-contact feedback (module docstring).

    mesh_f[m] = (k_m N/m, c_m N s/m, backlash m (inf = no back flank), damper engagement rho (state: K_A / k_m of
    the last sample, so the damper engages one sample after the teeth touch), next rho, damping factor: the tooth
    damper is c_m x this factor x rho, 1 = the linear mesh's damper) ; mesh_i[m] = (model, contact_loss, coupled:
    sweep to the coupled solution, module docstring)
    with model 0 = constant stiffness k_m (one virtual pair, no errors), 1 = tooth-pair tables. eps_q[m] =
    (epsilon_gamma, grid points per pitch Q, index of the last grid point). z, dF (last sample's solution, the
    first guess), active (bit masks) are updated in place. dFout[k, m] = dF, Fout[k, m] = tooth force (N).
    stats += (iterations, samples not converged, mesh-samples with no pair in contact). obs [2 nm], kl, el
    [nm, MAX_PAIRS], npair [nm] (int64): work arrays (compiled without reference counting: no allocation here,
    no per-view atomic counts); pfloor [nm], prow [nm, MAX_PAIRS, 3] (int64): the pairs' table rows, kept between
    calls (pfloor = a value no phase has, e.g. INT64_MIN, after the tables change)."""
    nz = lam_re.shape[0]
    n = W.shape[0]
    nm = theta.shape[1]
    nobs = cobs.shape[0]
    for k in range(n):
        xk = X[k]
        for j in range(2 * nz):
            xk[j] = z[j]
        pk = P[k]
        for r in range(nobs):
            row = cobs[r]
            s = pk[r]
            for j in range(2 * nz):
                s += row[j] * z[j]
            obs[r] = s
        for m in range(nm):
            if mesh_i[m, 0] == 1:
                th = theta[k, m]
                x = (th - math.floor(th)) * eps_q[m, 1]
                i0 = int(x)
                npair[m] = _pairs(th, x - i0, i0, m, eps_q, hunt, t1map, t2map, mapofs, v1, v2, v1ofs, v2ofs,
                                  nv2, kofs, ktab, e1tab, e2tab, e1ofs, e2ofs, kl[m], el[m], pfloor, prow)
            else:
                kl[m, 0] = mesh_f[m, 0]
                el[m, 0] = 0.0
                npair[m] = 1
        converged = False
        coupled = mesh_i[0, 2] != 0     # strongly coupled meshes (planetary stages): sweep to the coupled solution
        for it in range(MAX_ITERATIONS):
            stats[0] += 1
            changed = False
            for m in range(nm):
                km = mesh_f[m, 0]
                back = mesh_f[m, 2]
                loss = mesh_i[m, 1]
                p = obs[2 * m] - delta[k, m]
                pd = obs[2 * m + 1] - ddelta[k, m]
                for q in range(nm):
                    p += dfb[2 * m, q] * dF[q]
                    pd += dfb[2 * m + 1, q] * dF[q]
                mask = 0
                for ip in range(npair[m]):
                    d = p - el[m, ip]
                    if d > 0.0 or loss == 0:
                        mask |= 1 << ip
                    elif d < -back:
                        mask |= 1 << (ip + MAX_PAIRS)
                if it > 0 and mask == active[m] and not coupled:
                    continue
                if not coupled or it == 0 or mask != active[m]:
                    changed = True
                active[m] = mask
                p0 = p - dfb[2 * m, m] * dF[m]          # deflection and rate without this mesh's own feedback
                pd0 = pd - dfb[2 * m + 1, m] * dF[m]
                new, ka = _solve_mesh(mask, npair[m], kl[m], el[m], km, mesh_f[m, 1], back,
                                      mesh_f[m, 3] * mesh_f[m, 5], p0, pd0, dfb[2 * m, m], dfb[2 * m + 1, m])
                if coupled and abs(new - dF[m]) > COUPLED_TOL_N + COUPLED_TOL_REL * abs(new):
                    changed = True
                dF[m] = new
            if not changed:
                converged = True
                break
        for m in range(nm):     # no tension (the damper can pull when the teeth separate): such a mesh carries 0
            km = mesh_f[m, 0]
            cm = mesh_f[m, 1]
            p = obs[2 * m] - delta[k, m]
            pd = obs[2 * m + 1] - ddelta[k, m]
            for q in range(nm):
                p += dfb[2 * m, q] * dF[q]
                pd += dfb[2 * m + 1, q] * dF[q]
            mask = active[m]
            # the contact law's force, as Fout below reports it (the feedback's k_m p + c pd + dF equals it only to
            # the Gauss-Seidel tolerance: another mesh's last dF moves this p through the hold's cross feedthrough)
            force = mesh_f[m, 1] * (mesh_f[m, 3] * mesh_f[m, 5]) * pd
            for ip in range(npair[m]):
                if mask & (1 << ip):
                    force += kl[m, ip] * (p - el[m, ip])
                elif mask & (1 << (ip + MAX_PAIRS)):
                    force += kl[m, ip] * (p - el[m, ip] + mesh_f[m, 2])
            front = mask & FRONT
            if mesh_i[m, 1] != 0 and (mask == 0 or (front and force < 0.0) or (not front and force > 0.0)):
                p0 = p - dfb[2 * m, m] * dF[m]
                pd0 = pd - dfb[2 * m + 1, m] * dF[m]
                dF[m], ka = _solve_mesh(0, 0, kl[m], el[m], km, cm, mesh_f[m, 2], 0.0, p0, pd0, dfb[2 * m, m],
                                        dfb[2 * m + 1, m])
                mask |= CLAMPED
                active[m] = mask
                ka = 0.0
            else:
                ka = 0.0
                for ip in range(npair[m]):
                    if mask & ((1 << ip) | (1 << (ip + MAX_PAIRS))):
                        ka += kl[m, ip]
            mesh_f[m, 4] = ka / km       # the damper's engagement at the next sample
        if not converged:
            stats[1] += 1
        for m in range(nm):
            dFout[k, m] = dF[m]
            mask = active[m]
            if mask == 0 or mask & CLAMPED:
                Fout[k, m] = 0.0
                stats[2] += 1
                continue
            p = obs[2 * m] - delta[k, m]
            pd = obs[2 * m + 1] - ddelta[k, m]
            for q in range(nm):
                p += dfb[2 * m, q] * dF[q]
                pd += dfb[2 * m + 1, q] * dF[q]
            f = 0.0
            for ip in range(npair[m]):   # the tooth force from the contact law itself: exactly 0 when separated
                if mask & (1 << ip):
                    f += kl[m, ip] * (p - el[m, ip])
                elif mask & (1 << (ip + MAX_PAIRS)):
                    f += kl[m, ip] * (p - el[m, ip] + mesh_f[m, 2])
            Fout[k, m] = f + mesh_f[m, 1] * (mesh_f[m, 3] * mesh_f[m, 5]) * pd
        for m in range(nm):
            mesh_f[m, 3] = mesh_f[m, 4]
        _advance(lam_re, lam_im, W[k], gfb, dF, z)
