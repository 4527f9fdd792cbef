"""Mesh and increment convergence of the SPP forces from a sweep file
(spp-sweep/1, the `GET /v1/sweeps/{id}/results.h5` of bench/convergence.sh):
per configuration (l_x, H_c), mesh size s and largest increment, the peaks B
(F_s) and C (F_n before B), the RMS differences of F_s and F_n against the
row before (the next coarser mesh, or the longer increments on one mesh),
and the largest increment-scale jump of F_n, all up to the onset of the snap.

The onset of the snap of a run is its last increment with kinetic energy at
most 1e-6 N mm (spp's SNAP_KINETIC_ENERGY: quasi-static increments stay below
1e-7); two runs are compared on u from the later first contact to the
earlier of their onsets, both curves interpolated linearly onto a 0.01 mm
grid, the RMS difference as % of the finer run's peak over that range.

The F_n jump of an increment is its distance from the straight line through
its two neighbours (in u), as % of the peak F_n: a smooth curve sampled at
any increment length gives a small value, a step at a facet edge about half
the step.

Usage: python convergence.py SWEEP.h5 (h5py and numpy; target/python-tests)
"""

import sys

import h5py
import numpy as np

QUASI_STATIC_KE = 1e-6


def runs(path):
    """{(lx, hc): {(s, largest increment): (u, fs, fn, u at first contact)}}
    up to each run's snap onset."""
    out = {}
    with h5py.File(path, "r") as f:
        for name, g in f["jobs"].items():
            a = g.attrs
            lx, hc, s = float(a["lx"]), float(a["hc"]), float(a["mesh_size"])
            step = float(a["max_increment"]) if "max_increment" in a else 0.2
            u, fs, fn, ke, uc = (g[k][:] for k in ("u", "shear_force", "normal_force",
                                                   "kinetic_energy", "u_contact"))
            quiet = np.nonzero(ke <= QUASI_STATIC_KE)[0]
            end = quiet[-1] + 1 if len(quiet) else len(u)
            touching = np.nonzero(np.isfinite(uc))[0]
            first = u[touching[0]] if len(touching) else u[-1]
            out.setdefault((lx, hc), {})[(s, step)] = (u[:end], fs[:end], fn[:end], first)
    return out


def peaks(u, fs, fn):
    b = int(np.argmax(fs))
    c = int(np.argmax(fn[: b + 1]))
    return (fs[b], u[b]), (fn[c], u[c])


def rms_percent(coarse, fine):
    """RMS differences of F_s and F_n (% of the fine run's peaks)."""
    u0 = max(coarse[3], fine[3])
    u1 = min(coarse[0][-1], fine[0][-1])
    grid = np.arange(u0, u1, 0.01)
    if len(grid) < 2:
        return float("nan"), float("nan")
    res = []
    for k in (1, 2):
        a = np.interp(grid, coarse[0], coarse[k])
        b = np.interp(grid, fine[0], fine[k])
        peak = np.max(np.abs(fine[k][fine[0] <= u1]))
        res.append(100 * np.sqrt(np.mean((a - b) ** 2)) / peak)
    return tuple(res)


def largest_jump(u, fn):
    if len(u) < 3:
        return float("nan")
    t = (u[1:-1] - u[:-2]) / (u[2:] - u[:-2])
    line = fn[:-2] + t * (fn[2:] - fn[:-2])
    return 100 * np.max(np.abs(fn[1:-1] - line)) / np.max(fn)


def main(path):
    print("| l_x | H_c | s | largest increment (mm) | increments | snap onset u (mm) | "
          "B: F_s (N) at u (mm) | C: F_n (N) at u (mm) | RMS F_s, F_n vs the row before | "
          "largest F_n jump |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for (lx, hc), by_s in sorted(runs(path).items(), key=lambda kv: (-kv[0][0], -kv[0][1])):
        prev = None
        for s, step in sorted(by_s, reverse=True):
            u, fs, fn, _ = by_s[(s, step)]
            (b, ub), (c, uc) = peaks(u, fs, fn)
            diff = ""
            if prev is not None:
                rs, rn = rms_percent(prev, by_s[(s, step)])
                diff = f"{rs:.2f}%, {rn:.2f}%"
            print(f"| {lx:g} | {hc:g} | {s:g} | {step:g} | {len(u)} | {u[-1]:.3f} | {b:.4f} at {ub:.3f} | "
                  f"{c:.4f} at {uc:.3f} | {diff} | {largest_jump(u, fn):.2f}% |")
            prev = by_s[(s, step)]


if __name__ == "__main__":
    main(sys.argv[1])
