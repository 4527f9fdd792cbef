#!/usr/bin/python3
"""The SPP problem of SPEC.md sections 1-3 solved with GetFEM (an independent peer of spp).

Two neo-Hookean bodies (pillar on a 15 x 15 x 9 substrate each, the geometry of
`spp simulate`), large-sliding Coulomb contact between the pillars' lateral and
tip surfaces, quasi-static, the top face of the top block driven in +y, the
bottom face of the bottom block fixed.

Discretisation:
* W = G/2 (I1bar - 3) + K/2 (J - 1)^2 written as a mixed u-p problem: GetFEM's
  Incompressible_Neo_Hookean (c1 = G/2) + the finite-strain incompressibility
  brick (p (1 - J)) + the term -(1/K) p q, so that p = -K (J - 1) and the
  energy is the compressible one. Q2 displacement, Q1 pressure (Taylor-Hood):
  pure Q2 locks at K = 100 G by 18-25% on these meshes.
* Contact: add_integral_large_sliding_contact_brick_raytracing (Alart-Curnier
  augmented Lagrangian, raytracing detection), one pass: one pillar is the slave
  (multiplier lambda, Q1 on its contact surface), the other the master. GetFEM's
  two-pass variant does not converge on this problem, so the result depends on
  which pillar is the slave (option --slave).
* Friction is incremental: the slip of a step is measured from the previous
  converged displacement (data w), so the result may depend on the step size;
  run two step sizes (--du).

The start position is spp's: the top pillar axis at y0 = -(sqrt(4R^2 - dx^2) + 0.1),
so the curved surfaces touch at u = 0.1 mm and u is spp's driver travel.

Forces, in spp's /history convention (docs/results.md): reaction = force of the
driver on the top body through its driven face = -integral of the Dirichlet
multiplier; F_s = reaction_y, F_n = -reaction_z (> 0 compressive).

Output: a CSV file, one row per converged step (columns in HEADER), preceded by
'# key = value' lines with the run parameters; state snapshots (npz) every
0.5 mm in --state-dir if given.

Usage: OPENBLAS_NUM_THREADS=1 /usr/bin/python3 spp_getfem.py --lx 1 --du 0.1 --u-max 5.1 --out run.csv
"""
import argparse
import os
import sys
import time

import numpy as np
import getfem as gf

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from spp_mesh import spp_body, set_regions  # noqa: E402

HEADER = ('step,u,u_contact,du,F_s,F_n,F_x,newton_iterations,step_time_s,'
          'Fc_x,Fc_y,Fc_z,CN,CS,CS_CN,CN_z,CS_z')
CONTACT, DRIVEN = 1, 2


def parse():
    p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    p.add_argument('--lx', type=float, default=1.0, help='lateral overlap l_x')
    p.add_argument('--hc', type=float, default=2.8, help='height of contact H_c (mm)')
    p.add_argument('--mu', type=float, default=0.4, help='Coulomb coefficient')
    p.add_argument('--shear-modulus', type=float, default=0.65, help='G (MPa)')
    p.add_argument('--bulk-ratio', type=float, default=100.0, help='K / G')
    p.add_argument('--radius', type=float, default=1.5)
    p.add_argument('--pillar-height', type=float, default=4.8)
    p.add_argument('--substrate', type=float, nargs=3, default=[15.0, 15.0, 9.0],
                   metavar=('W', 'L', 'T'), help='block width, length, thickness (mm); W = L')
    p.add_argument('--du', type=float, default=0.1, help='nominal step of u (mm)')
    p.add_argument('--u-max', type=float, default=5.1, help='last driver travel u (mm)')
    p.add_argument('--ns', type=int, default=4, help='elements per quarter of the circle (4 ns around)')
    p.add_argument('--nzc', type=int, default=8, help='element layers along a pillar')
    p.add_argument('--nzb', type=int, default=4, help='element layers through a block (graded)')
    p.add_argument('--nb', type=int, default=1, help='substrate bands from the square 2R to the block edge')
    p.add_argument('--h-top', type=float, default=0.6, help='top substrate layer thickness (mm)')
    p.add_argument('--slave', choices=('bottom', 'top'), default='bottom',
                   help='which pillar carries the contact multiplier (one-pass contact)')
    p.add_argument('--release-distance', type=float, default=0.75, help='raytracing reach (mm)')
    p.add_argument('--r-aug', type=float, default=1.0, help='augmentation parameter r (MPa/mm)')
    p.add_argument('--max-iter', type=int, default=10,
                   help='Newton iterations before the step is halved (steps converge in 3-6)')
    p.add_argument('--verbose', action='store_true', help="print GetFEM's Newton residuals")
    p.add_argument('--max-res', type=float, default=1e-5,
                   help="GetFEM's Newton tolerance: residual norm relative to its estimate of the "
                        "load; a converging step goes 1e-4 -> 1e-8 in one iteration, while a step "
                        "whose stick/slip set hesitates stalls near 1e-5")
    p.add_argument('--restart', default='',
                   help='continue from a snapshot (npz of --state-dir) of a run with the same mesh')
    p.add_argument('--out', required=True, help='CSV output file')
    p.add_argument('--state-dir', default='', help='folder for npz snapshots every 0.5 mm')
    a = p.parse_args()
    if not (0 < a.lx <= 1 and 0 < a.hc <= a.pillar_height):
        p.error('need 0 < lx <= 1 and 0 < hc <= pillar height (the pillars must touch)')
    if a.substrate[0] != a.substrate[1]:
        p.error('the O-grid mesh needs a square block (W = L)')
    return a


def build(a):
    G = a.shear_modulus
    K = a.bulk_ratio * G
    R, L = a.radius, a.pillar_height
    W, _, T = a.substrate
    dx = 2 * R * (1 - a.lx)
    y0 = -(np.sqrt(max(4 * R * R - dx * dx, 0.0)) + 0.1)
    g = 2 * L - a.hc
    bodies = {  # name: (x0, y0, z0, up)
        '0': (-0.5 * dx, 0.0, 0.0, True),
        '1': (0.5 * dx, y0, g, False),
    }
    md = gf.Model('real')
    md.add_initialized_data('K', [K])
    mims, mult, meshes = {}, {}, {}
    for nm, (xb, yb, zb, up) in bodies.items():
        m = spp_body(R, L, W, T, a.ns, max(a.ns // 2, 1), 1, 2 * R, a.nb, 2.0, a.nzc, a.nzb,
                     a.h_top, xb, yb, zb, up)
        set_regions(m, R, L, xb, yb, zb, up, DRIVEN, CONTACT)
        meshes[nm] = m
        mf = gf.MeshFem(m, 3)
        mf.set_classical_fem(2)
        mfp = gf.MeshFem(m, 1)
        mfp.set_classical_fem(1)
        mim = gf.MeshIm(m, gf.Integ('IM_GAUSS_PARALLELEPIPED(3,5)'))
        mims[nm] = mim
        u, p = 'u' + nm, 'p' + nm
        md.add_fem_variable(u, mf)
        md.add_fem_data('w' + nm, mf)  # previous converged displacement (friction)
        md.add_fem_variable(p, mfp)
        md.add_finite_strain_elasticity_brick(mim, 'Incompressible_Neo_Hookean', u, '[%.17g]' % (G / 2))
        md.add_finite_strain_incompressibility_brick(mim, u, p)
        md.add_linear_term(mim, '-(1/K)*%s*Test_%s' % (p, p))
        md.add_initialized_data('D' + nm, [0.0, 0.0, 0.0])
        ib = md.add_Dirichlet_condition_with_multipliers(mim, u, 1, DRIVEN, 'D' + nm)
        mult[nm] = md.mult_varname_Dirichlet(ib)
    s, ms = ('0', '1') if a.slave == 'bottom' else ('1', '0')
    mfl = gf.MeshFem(meshes[s], 3)
    mfl.set_classical_fem(1)
    md.add_filtered_fem_variable('lambda', mfl, CONTACT)
    md.add_initialized_data('r', [a.r_aug])
    md.add_initialized_data('f', [a.mu])
    md.add_initialized_data('alpha', [1.0])
    ic = md.add_integral_large_sliding_contact_brick_raytracing('r', a.release_distance, 'f', 'alpha', 0)
    md.add_slave_contact_boundary_to_large_sliding_contact_brick(ic, mims[s], CONTACT, 'u' + s, 'lambda', 'w' + s)
    md.add_master_contact_boundary_to_large_sliding_contact_brick(ic, mims[ms], CONTACT, 'u' + ms, 'w' + ms)
    return md, mims, mult, s


def integral(md, mim, expr, region):
    return np.array([gf.asm_generic(mim, 0, '(%s)(%d)' % (expr, k + 1), region, md) for k in range(3)])


def measure(md, mims, mult, s):
    """Driver reaction on the top body; on the lower pillar, the contact
    resultant and its normal-pressure and friction parts (vectors; the
    normal is the slave's current normal)."""
    reaction = -integral(md, mims['1'], mult['1'], DRIVEN)
    n = 'Transformed_unit_vector(Grad_u%s, Normal)' % s
    lam_n = '(lambda.%s)*%s' % (n, n)
    sign = 1.0 if s == '0' else -1.0  # lambda is the traction on the slave; report it on the lower pillar
    fc = sign * integral(md, mims[s], 'lambda', CONTACT)
    cn = sign * integral(md, mims[s], lam_n, CONTACT)
    cs = sign * integral(md, mims[s], 'lambda-%s' % lam_n, CONTACT)
    return reaction, fc, cn, cs


def main():
    a = parse()
    gf.util_trace_level(0)
    gf.util_warning_level(0)
    t_build = time.time()
    md, mims, mult, s = build(a)
    print('dofs %d (build %.1f s)' % (md.nbdof(), time.time() - t_build), flush=True)
    if a.state_dir:
        os.makedirs(a.state_dir, exist_ok=True)
    out = open(a.out, 'w')
    for k, v in sorted(vars(a).items()):
        out.write('# %s = %s\n' % (k, v))
    out.write('# dofs = %d\n# code = GetFEM (python3-getfem)\n' % md.nbdof())
    out.write(HEADER + '\n')
    out.flush()
    # Steps land on u = 0.05, 0.1 (first touch), then 0.1 + k du, so that runs
    # with different du share their points; a step that fails is halved.
    u_first = 0.1
    grid = [0.05, u_first] + [u_first + k * a.du for k in range(1, int((a.u_max - u_first) / a.du + 1e-9) + 1)]
    if grid[-1] < a.u_max - 1e-9:
        grid.append(a.u_max)
    t0, u, h, step, h_min, saved = time.time(), 0.0, a.du, 0, a.du / 64, 0
    if a.restart:
        snap = np.load(a.restart)
        md.to_variables(snap['X'])
        u = float(snap['u'])
        saved = int(u / 0.5 + 1e-9)
        grid = [x for x in grid if x > u + 1e-9] or [a.u_max]
        out.write('# restarted_from = %s (u = %g)\n' % (a.restart, u))
    while u < grid[-1] - 1e-9:
        for nm in '01':
            md.set_variable('w' + nm, md.variable('u' + nm))
        x0 = md.from_variables()
        un = min(u + h, next(x for x in grid if x > u + 1e-9))
        md.set_variable('D1', [0.0, un, 0.0])
        t1 = time.time()
        try:
            opts = ('max_iter', a.max_iter, 'max_res', a.max_res, 'lsolver', 'mumps')
            nit, conv = md.solve(*(opts + (('noisy',) if a.verbose else ())))
        except RuntimeError as e:
            nit, conv = -1, 0
            print('  u=%.4f solver error: %s' % (un, str(e).splitlines()[-1][:120]), flush=True)
        if not conv:
            md.to_variables(x0)
            h = 0.5 * (un - u)
            print('  u=%.4f not converged (it=%d), step -> %g' % (un, nit, h), flush=True)
            if h < h_min:
                print('step below %g: stopping at u=%.4f' % (h_min, u), flush=True)
                break
            continue
        step += 1
        dstep = un - u
        u = un
        reaction, fc, cn, cs = measure(md, mims, mult, s)
        cn_abs, cs_abs = np.linalg.norm(cn), np.linalg.norm(cs)
        dt = time.time() - t1
        row = [step, u, u - u_first, dstep, reaction[1], -reaction[2], reaction[0], nit, dt,
               fc[0], fc[1], fc[2], cn_abs, cs_abs, cs_abs / cn_abs if cn_abs > 0 else float('nan'),
               cn[2], cs[2]]
        out.write(','.join('%.8g' % v for v in row) + '\n')
        out.flush()
        print('u=%.4f it=%2d F_s=%.5f F_n=%.5f CN=%.4f CS/CN=%.3f %.1fs' %
              (u, nit, reaction[1], -reaction[2], cn_abs, row[14], dt), flush=True)
        if nit <= 6:
            h = min(a.du, 2 * h)
        if a.state_dir and int(u / 0.5 + 1e-9) > saved:
            saved = int(u / 0.5 + 1e-9)
            np.savez(os.path.join(a.state_dir, 'state_u%.2f.npz' % u), X=md.from_variables(), u=u)
    out.write('# total_time_s = %.1f\n' % (time.time() - t0))
    out.close()
    print('finished at u=%.4f in %.1f s' % (u, time.time() - t0), flush=True)


if __name__ == '__main__':
    main()
