"""A cavity run's Ghia errors against time: the snapshot errors (profiles.nc) every few l/U, and the
mean over windows of one l/U ending there (centre lines interpolated linearly to Ghia's points:
approximate; misprints not excluded here)."""
import sys
import numpy as np, xarray as xr
d = sys.argv[1]
ends = [float(a) for a in sys.argv[2:]]
ds = xr.open_dataset(f"{d}/profiles.nc")
t = ds.time.values
gy, gu = ds.ghia_y.values, ds.ghia_u.values; gx, gv = ds.ghia_x.values, ds.ghia_v.values
iu = (gy > 0) & (gy < 1); iv = (gx > 0) & (gx < 1)
for T in ends:
    k = np.argmin(abs(t - T))
    sel = (t >= T - 1.0 - 1e-9) & (t <= T + 1e-9)
    u = ds.u.values[sel].mean(0); v = ds.v.values[sel].mean(0)
    eu = np.abs(np.interp(gy[iu], ds.y_line.values, u) - gu[iu]).max()
    ev = np.abs(np.interp(gx[iv], ds.x_line.values, v) - gv[iv]).max()
    print(f"t = {t[k]:5.1f}: snapshot {ds.ghia_u_error.values[k]:.4f} / {ds.ghia_v_error.values[k]:.4f}; "
          f"reference {ds.reference_u_error.values[k]:.4f} / {ds.reference_v_error.values[k]:.4f}; "
          f"window mean (interp) {eu:.4f} / {ev:.4f}; vortex ({ds.vortex_x.values[k]:.4f}, {ds.vortex_y.values[k]:.4f})")
