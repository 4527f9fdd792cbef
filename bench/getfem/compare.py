#!/usr/bin/python3
"""Compare force curves of GetFEM (CSV of spp_getfem.py) or spp (HDF5 /history).

usage: compare.py A B [U_MAX]
A and B are each a GetFEM CSV or an spp result file (.h5). Prints, on the
common range of u (up to U_MAX if given): F_s and F_n of both at every
0.5 mm, the F_s peak, the first F_n peak C (the first local maximum of F_n
above half its largest value that the curve then falls below by more than
3% of it), and the RMS
difference of F_s and F_n as % of B's peak of each, the curves compared on
A's points with B linearly interpolated. u is spp's driver travel (first
touch at u = 0.1 mm in both codes).
"""
import sys

import numpy as np


def load(path):
    """(u, F_s, F_n) arrays, u increasing, starting at u = 0 with zero force."""
    if path.endswith('.h5'):
        import h5py
        with h5py.File(path, 'r') as f:
            h = f['history']
            u, fs, fn = h['u'][:], h['shear_force'][:], h['normal_force'][:]
    else:
        with open(path) as f:
            lines = [ln for ln in f if not ln.startswith('#')]
        cols = lines[0].strip().split(',')
        d = np.array([[float(x) for x in ln.split(',')] for ln in lines[1:]], ndmin=2)
        u, fs, fn = (d[:, cols.index(c)] for c in ('u', 'F_s', 'F_n'))
    return np.r_[0.0, u], np.r_[0.0, fs], np.r_[0.0, fn]


def first_peak(u, f):
    """(u, value) of the first local maximum above half the largest value
    that the curve later drops below by more than 3% of it (wiggles of the
    rising part do not count); the largest value if there is none."""
    for i in range(1, len(f) - 1):
        if f[i] >= f[i - 1] and f[i] >= f[i + 1] and f[i] > 0.5 * np.max(f):
            if np.any(f[i + 1:] < 0.97 * f[i]):
                return u[i], f[i]
    i = int(np.argmax(f))
    return u[i], f[i]


def rms(ua, fa, ub, fb, ref):
    """RMS of fa - fb on A's points (B interpolated), % of ref."""
    return 100.0 * np.sqrt(np.mean((fa - np.interp(ua, ub, fb)) ** 2)) / ref


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    a, b = load(sys.argv[1]), load(sys.argv[2])
    top = min(a[0][-1], b[0][-1])
    if len(sys.argv) > 3:
        top = min(top, float(sys.argv[3]))
    ka, kb = a[0] <= top + 1e-9, b[0] <= top + 1e-9
    b_all = b  # interpolation uses B's points beyond the range too
    a = [x[ka] for x in a]
    b = [x[kb] for x in b]
    print('A = %s\nB = %s\ncommon range u in [0, %.3f] mm' % (sys.argv[1], sys.argv[2], top))
    print('| u (mm) | F_s A | F_s B | F_n A | F_n B |')
    print('|---|---|---|---|---|')
    for uu in np.arange(0.5, top + 1e-9, 0.5):
        print('| %.1f | %.4f | %.4f | %.4f | %.4f |' % (uu, np.interp(uu, a[0], a[1]), np.interp(uu, b_all[0], b_all[1]),
                                                      np.interp(uu, a[0], a[2]), np.interp(uu, b_all[0], b_all[2])))
    sa, sb = np.max(a[1]), np.max(b[1])
    ca, cb = first_peak(a[0], a[2]), first_peak(b[0], b[2])
    print('F_s peak on the range: A %.4f at %.3f, B %.4f at %.3f (A/B - 1 = %+.1f%%)' % (
        sa, a[0][np.argmax(a[1])], sb, b[0][np.argmax(b[1])], 100 * (sa / sb - 1)))
    print('first F_n peak C: A %.4f at %.3f, B %.4f at %.3f (A/B - 1 = %+.1f%%)' % (
        ca[1], ca[0], cb[1], cb[0], 100 * (ca[1] / cb[1] - 1)))
    print('F_n at the end of the range: A %.4f, B %.4f' % (np.interp(top, a[0], a[2]), np.interp(top, b_all[0], b_all[2])))
    print('RMS difference F_s: %.1f%% of B peak; F_n: %.1f%% of B peak (max F_n of B on the range %.4f)' % (
        rms(a[0], a[1], b_all[0], b_all[1], sb), rms(a[0], a[2], b_all[0], b_all[2], np.max(b[2])), np.max(b[2])))


if __name__ == '__main__':
    main()
