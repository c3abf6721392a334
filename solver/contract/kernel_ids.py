"""The kernels' names, ids and support radius: plain constants (no numba), so the run configuration
(``solver/contract/config.py``) and the job layer can use them without compiling anything."""

CUBIC_SPLINE = 0
WENDLAND_C2 = 1
KERNEL_IDS = {"cubic_spline": CUBIC_SPLINE, "wendland_c2": WENDLAND_C2}
SUPPORT = 2.0  # support radius in units of h, for both kernels
