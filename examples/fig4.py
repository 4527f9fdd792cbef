"""The paper's Fig. 4 layout from a sweep file of spp: the shear force F_s
(a) and the normal force F_n (b) against the driver displacement u, one
curve per height of contact H_c, at l_x = 1.

    python3 examples/fig4.py sweep.h5 [fig4.png]

sweep.h5 is `GET /v1/sweeps/{id}/results.h5` (docs/results.md, "The sweep
file"); jobs at another l_x are left out. Needs h5py, numpy, matplotlib."""
import sys

import h5py
import matplotlib

matplotlib.use("Agg")  # a file, no display needed
import matplotlib.pyplot as plt  # noqa: E402

LX = 1.0

sweep_path = sys.argv[1]
out = sys.argv[2] if len(sys.argv) > 2 else "fig4.png"

curves = {}  # H_c -> (u, F_s, F_n), the first job of each height
with h5py.File(sweep_path, "r") as f:
    for job in f["jobs"].values():
        if abs(job.attrs["lx"] - LX) > 1e-9:
            continue
        hc = float(job.attrs["hc"])
        curves.setdefault(hc, (job["u"][()], job["shear_force"][()], job["normal_force"][()]))
if not curves:
    sys.exit(f"{sweep_path}: no job at l_x = {LX}")

fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4), sharex=True)
for hc in sorted(curves, reverse=True):
    u, fs, fn = curves[hc]
    a.plot(u, fs, label=f"$H_c$ = {hc:g} mm")
    b.plot(u, fn, label=f"$H_c$ = {hc:g} mm")
a.set(xlabel="u (mm)", ylabel="$F_s$ (N)", title=f"(a) shear force, $l_x$ = {LX:g}")
b.set(xlabel="u (mm)", ylabel="$F_n$ (N)", title=f"(b) normal force, $l_x$ = {LX:g}")
a.legend()
fig.tight_layout()
fig.savefig(out, dpi=120)
print(f"{out}: {len(curves)} heights of contact, H_c = {sorted(curves, reverse=True)} mm")
