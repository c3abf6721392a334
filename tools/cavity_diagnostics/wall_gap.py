"""Mean distance of a run's first fluid layer (within 1.5 dx of a wall) to the nearest wall
particle, per second snapshot, in dx. usage: wall_gap.py RUN_DIR..."""
import sys, glob, json
import numpy as np, h5py
for d in sys.argv[1:]:
    dx = json.load(open(f"{d}/summary.json"))["derived"]["dx"]
    out = []
    for f in sorted(glob.glob(f"{d}/particles/*.h5"))[::2]:
        with h5py.File(f) as g:
            t = float(g.attrs["time"]); x = g["position"][()]; k = g["kind"][()]; rho = g["density"][()]
        xf, xw = x[k == 0], x[k != 0]
        dmin = np.sqrt(((xf[:, None, :] - xw[None, :, :]) ** 2).sum(-1)).min(1) / dx
        first = dmin < 1.5
        out.append(f"t {t:.2f}: first layer {dmin[first].mean():.4f} dx ({first.sum()}), closest {dmin.min():.3f}, mean rho / rho0 {rho[k == 0].mean() / json.load(open(f'{d}/summary.json'))['parameters']['rho0']:.5f}")
    print(d); print("  " + "\n  ".join(out))
