"""d(mean rho)/dt of a cavity run's fluid split into the density diffusion and the rest (the
continuity), from its snapshots: the model is rebuilt on each snapshot's state and evaluated with
and without the diffusion; then where the last snapshot's net compression is (corners, wall rows,
interior). usage: budget.py RUN_DIR [the run's --set overrides as k=v ...]"""
import sys, glob, json
import numpy as np, h5py
from solver.contract.config import resolve
from solver.numerics.setup import build
d = sys.argv[1]
def value(text):
    try:
        return float(text)
    except ValueError:
        return text


over = {k: value(v) for k, v in (a.split("=", 1) for a in sys.argv[2:])}
params = json.load(open(f"{d}/summary.json"))["parameters"]
RHO0, L = params["rho0"], params["length"]
def model_at(f, diffusion):
    run = resolve("cavity", {**over, "density_diffusion": diffusion})
    m = build(run)
    with h5py.File(f) as g:
        t = float(g.attrs["time"]); ids = g["id"][()]; x = g["position"][()]; v = g["velocity"][()]; rho = g["density"][()]
    n = m.n_own
    idx = np.searchsorted(ids, m.p.id[:n])
    m.p.x[:n] = x[idx]; m.p.v[:n] = v[idx]; m.p.rho[:n] = rho[idx]
    wall = m.p.kind[:n] != 0
    m.p.v[:n][wall] = 0.0  # as in the solver: walls never move (the lid's U is in wall_v, for the viscous term)
    m.rebuild()
    m.evaluate()
    return t, m
for f in sorted(glob.glob(f"{d}/particles/*.h5"))[1::2]:
    t, a = model_at(f, "antuono")
    _, b = model_at(f, "none")
    n = a.n_own
    fl = a.p.kind[:n] == 0
    tot = a.drho[:n][fl].mean() / RHO0
    cont = b.drho[:n][fl].mean() / RHO0
    print(f"t {t:.2f}: d(mean rho)/dt / rho0 total {tot:+.3e} = continuity {cont:+.3e} + diffusion {tot - cont:+.3e}")

# where the continuity's net compression is, at the last snapshot evaluated (model b: no diffusion)
f = sorted(glob.glob(f"{d}/particles/*.h5"))[-1]
t, a = model_at(f, "antuono")
n = a.n_own; fl = a.p.kind[:n] == 0
x = a.p.x[:n][fl]; D = a.drho[:n][fl] / RHO0
dx = a.scheme.dx
near = lambda cx, cy, r: np.hypot(x[:, 0] - cx, x[:, 1] - cy) < r * dx
tot = D.sum()
for name, mask in (("lid corner left (3 dx)", near(0, L, 3)), ("lid corner right (3 dx)", near(L, L, 3)),
                   ("bottom corners (3 dx)", near(0, 0, 3) | near(L, 0, 3)),
                   ("lid row (y > l - 2 dx)", x[:, 1] > L - 2 * dx),
                   ("side and bottom rows (2 dx)", (x[:, 0] < 2 * dx) | (x[:, 0] > L - 2 * dx) | (x[:, 1] < 2 * dx)),
                   ("interior", (x[:, 0] > 2 * dx) & (x[:, 0] < L - 2 * dx) & (x[:, 1] > 2 * dx) & (x[:, 1] < L - 2 * dx))):
    print(f"  t {t:.2f} {name:30s} sum D / rho0 {D[mask].sum():+.3e} ({D[mask].sum() / tot:+.0%} of {tot:+.3e}), {mask.sum()} particles")
