"""(Cubic spline runs.) Interior fluid: the state density against the summation density sum_b m_b W_ab of the same
particle positions (walls included), per snapshot: does the density variable drift from the
particles' arrangement? usage: sum_density.py RUN_DIR..."""
import sys, glob, json
import numpy as np, h5py
from solver.numerics.neighbours import Grid
for d in sys.argv[1:]:
    s = json.load(open(f"{d}/summary.json")); h = s["derived"]["h0"]; dx = s["derived"]["dx"]
    L, rho0 = s["parameters"]["length"], s["parameters"]["rho0"]
    norm = 10.0 / (7.0 * np.pi)
    def W(r):
        q = r / h
        return norm / h ** 2 * np.where(q < 1, 1 - 1.5 * q ** 2 + 0.75 * q ** 3, np.where(q < 2, 0.25 * (2 - q) ** 3, 0.0))
    print(d)
    for f in sorted(glob.glob(f"{d}/particles/*.h5"))[::2]:
        with h5py.File(f) as g:
            t = float(g.attrs["time"]); x = g["position"][()]; k = g["kind"][()]; rho = g["density"][()]; m = g["mass"][()]
        n = len(x)
        grid = Grid(x.min(0) - 2 * h, x.max(0) + 2 * h, 2 * h)
        _, (order, hstart, hnbr) = grid.lists(np.ascontiguousarray(x), np.arange(n), np.zeros(n, np.int8), n, 2 * h)
        a = np.repeat(order, np.diff(hstart)); b = hnbr.astype(np.int64)
        w = W(np.linalg.norm(x[a] - x[b], axis=1))
        rs = m * W(0.0)
        np.add.at(rs, a, m[b] * w); np.add.at(rs, b, m[a] * w)
        inner = (k == 0) & (x[:, 0] > 3 * dx) & (x[:, 0] < L - 3 * dx) & (x[:, 1] > 3 * dx) & (x[:, 1] < L - 3 * dx)
        print(f"  t {t:.2f}: interior state rho {rho[inner].mean() / rho0:.5f}, summation rho {rs[inner].mean() / rho0:.5f}, "
              f"difference {(rho[inner] - rs[inner]).mean() / rho0:+.5f}")
