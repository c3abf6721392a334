"""(Cubic spline runs.) The paper cavity's fluid mean density over time, and the density diffusion's predicted volume
loss rate d(sum V)/dt / sum V = 2 delta h c0 sum_pairs F V_a V_b (rho_a - rho_b)^2/(rho_a rho_b) / sum V
at each snapshot (fluid-fluid pairs within the support), against the observed d(mean rho)/dt / rho.
usage: volume_loss.py RUN_DIR"""
import sys, glob, json
import numpy as np, h5py
from solver.numerics.neighbours import Grid
d = sys.argv[1]
s = json.load(open(f"{d}/summary.json")); p = s["parameters"]
h = s["derived"]["h0"]; c0 = p["sound_speed"]; delta = p["delta"]
norm = 10.0 / (7.0 * np.pi)
def F(r):  # (1/r) dW/dr of the cubic spline, 2D
    q = r / h
    out = np.where(q < 1.0, -3.0 + 2.25 * q, -0.75 * (2.0 - q) ** 2 / np.maximum(q, 1e-12))
    return norm / h ** 4 * np.where(q < 2.0, out, 0.0)
rows = []
for f in sorted(glob.glob(f"{d}/particles/*.h5")):
    with h5py.File(f) as g:
        t = float(g.attrs["time"])
        x, rho, m, kind = g["position"][()], g["density"][()], g["mass"][()], g["kind"][()]
    fl = kind == 0
    xf, rf, mf = x[fl], rho[fl], m[fl]
    V = mf / rf
    n = len(xf)
    grid = Grid(xf.min(0) - 2 * h, xf.max(0) + 2 * h, 2 * h)
    _, (order, hstart, hnbr) = grid.lists(np.ascontiguousarray(xf), np.arange(n), np.zeros(n, np.int8), n, 2 * h)
    a = np.repeat(order, np.diff(hstart)); b = hnbr.astype(np.int64)
    r = np.linalg.norm(xf[a] - xf[b], axis=1)
    rate = 2 * delta * h * c0 * np.sum(F(r) * V[a] * V[b] * (rf[a] - rf[b]) ** 2 / (rf[a] * rf[b])) / V.sum()
    rows.append((t, rf.mean() / p["rho0"], rate))
rows = np.array(rows)
obs = np.gradient(rows[:, 1], rows[:, 0]) / rows[:, 1]
for (t, mr, rate), o in zip(rows, obs):
    print(f"t {t:.3f}  mean rho/rho0 {mr:.6f}  observed d ln(mean rho)/dt {o:+.4e}  predicted -d ln(sum V)/dt {-rate:+.4e}")
