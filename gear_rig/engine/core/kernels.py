"""Per-sample kernels of the engine's core: the diagonal modal scan (the linear part, no contact mesh) and the
active input columns of a block (unbalance, transmission error, load torque, acceleration). Compiled by numba (see
`gear_rig.engine.base.jit`); plain Python with the same arithmetic without it. The contact meshes' scan is
`gear_rig.engine.mesh.kernels.contact_scan`.

State layout: z = [Re z~_1 .. Re z~_nz, Im z~_1 .. Im z~_nz] (the causal first-order-hold state of
`gear_rig.engine.core.reduction.DiscreteSystem`); a precomputed injection row W[k] = g u_k has the same layout.
"""

from __future__ import annotations

import math

from gear_rig.engine.base.jit import njit


@njit(refcount=False)
def scan(lam_re, lam_im, W, z, X):
    """z_{k+1} = lam z_k + W[k] for the rows of W; X[k, :2nz] = z_k (state before sample k); z updated in place."""
    nz = lam_re.shape[0]
    n = W.shape[0]
    for k in range(n):
        xk = X[k]
        wk = W[k]
        for j in range(nz):
            a = z[j]
            b = z[nz + j]
            xk[j] = a
            xk[nz + j] = b
            z[j] = lam_re[j] * a - lam_im[j] * b + wk[j]
            z[nz + j] = lam_re[j] * b + lam_im[j] * a + wk[nz + j]



@njit(refcount=False)
def unbalance_and_mesh_inputs(speed, accel, cs, sn, torque, direction, body_shaft, body_ratio, ue_re, ue_im,
                              mesh_shaft, mesh_teeth, mesh_rate, te_ofs, te_order, te_amp, te_phase, loaded,
                              ecc_ofs, ecc_shaft, ecc_e, ecc_ratio, ecc_cp, ecc_sp, ecc_ax, ecc_ay, phi, want_delta,
                              out):
    """The active input columns: [fx, fy of each unbalanced body] [delta per mesh, delta_dot per mesh (if
    want_delta)] [torque x direction] [accel], as gear_rig/engine/core/inputs.py's numpy `build` computes them
    (loaded[m]: the loaded transmission error of a linear mesh per N m of load torque)."""
    n = speed.shape[0]
    nb = body_shaft.shape[0]
    nm = mesh_shaft.shape[0]
    for k in range(n):
        w = speed[k]
        a = accel[k]
        for b in range(nb):
            s = body_shaft[b]
            cb = cs[k, s]
            sb = sn[k, s]
            cc = cb * ue_re[b] - sb * ue_im[b]
            ss = cb * ue_im[b] + sb * ue_re[b]
            om = w * body_ratio[b]
            om2 = om * om
            al = a * body_ratio[b]
            out[k, 2 * b] = om2 * cc + al * ss
            out[k, 2 * b + 1] = om2 * ss - al * cc
        j = 2 * nb
        if want_delta:
            for m in range(nm):
                d = 0.0
                dd = 0.0
                ph = mesh_teeth[m] * phi[k, mesh_shaft[m]]
                rate = mesh_rate[m] * w
                for t in range(te_ofs[m], te_ofs[m + 1]):
                    arg = te_order[t] * ph + te_phase[t]
                    d += te_amp[t] * math.cos(arg)
                    dd -= te_amp[t] * te_order[t] * math.sin(arg) * rate
                if loaded[m] != 0.0:
                    d -= loaded[m] * torque[k] * math.cos(ph)
                for g in range(ecc_ofs[m], ecc_ofs[m + 1]):
                    s = ecc_shaft[g]
                    ce = cs[k, s] * ecc_cp[g] - sn[k, s] * ecc_sp[g]
                    se = sn[k, s] * ecc_cp[g] + cs[k, s] * ecc_sp[g]
                    d -= ecc_e[g] * (ecc_ax[g] * ce + ecc_ay[g] * se)
                    dd -= ecc_e[g] * ecc_ratio[g] * w * (ecc_ay[g] * ce - ecc_ax[g] * se)
                out[k, j + m] = d
                out[k, j + nm + m] = dd
            j += 2 * nm
        out[k, j] = torque[k] * direction[k]
        out[k, j + 1] = a


@njit(refcount=False)
def output_rows(X, C, Y):
    """Y[k, j] = X[k] . C[j] (the output product, gear_rig/engine/core/products.py): rows in pairs (C has an even
    number of rows), samples in fours, then one by one. The two rows of a tile are the same expression and every tile
    runs the same code, so a row's samples are the same bits whichever rows are computed with it."""
    n, K = X.shape
    p = C.shape[0]
    k = 0
    while k + 4 <= n:
        x0 = X[k]
        x1 = X[k + 1]
        x2 = X[k + 2]
        x3 = X[k + 3]
        for j in range(0, p, 2):
            c = C[j]
            d = C[j + 1]
            s0 = 0.0
            s1 = 0.0
            s2 = 0.0
            s3 = 0.0
            t0 = 0.0
            t1 = 0.0
            t2 = 0.0
            t3 = 0.0
            for i in range(K):
                ci = c[i]
                di = d[i]
                a0 = x0[i]
                a1 = x1[i]
                a2 = x2[i]
                a3 = x3[i]
                s0 += a0 * ci
                s1 += a1 * ci
                s2 += a2 * ci
                s3 += a3 * ci
                t0 += a0 * di
                t1 += a1 * di
                t2 += a2 * di
                t3 += a3 * di
            Y[k, j] = s0
            Y[k + 1, j] = s1
            Y[k + 2, j] = s2
            Y[k + 3, j] = s3
            Y[k, j + 1] = t0
            Y[k + 1, j + 1] = t1
            Y[k + 2, j + 1] = t2
            Y[k + 3, j + 1] = t3
        k += 4
    while k < n:
        x0 = X[k]
        for j in range(0, p, 2):
            c = C[j]
            d = C[j + 1]
            s0 = 0.0
            t0 = 0.0
            for i in range(K):
                a0 = x0[i]
                s0 += a0 * c[i]
                t0 += a0 * d[i]
            Y[k, j] = s0
            Y[k, j + 1] = t0
        k += 1
