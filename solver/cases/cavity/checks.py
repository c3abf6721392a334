"""The lid-driven cavity's validation checks (`wcsph validate`, solver/validation/checks.py): the
paper's Re = 1 vortex centre (every snapshot after one viscous time), and Ghia, Ghia & Shin (1982)'s
centre lines at Re = 100, 400 and 1000 (wcsph's targets), each with the density band."""
from solver.cases.cavity.ghia import VORTEX_CENTRE_GHIA
from solver.validation.checks import Target, declare

GHIA = "Ghia, Ghia & Shin (1982)"
REFERENCE = "converged solution (tools/cavity_reference; Botella & Peyret 1998 at Re = 1000)"
RE1 = "Schreiber & Keller (1983); the paper (0.50, 0.765)"
_PLOTS = ("cavity_centrelines.png", "cavity_velocity.png")
# Re = U l / nu with U = 1 mm/s and l = 1 mm (l/U = 1 s): Re = 100, 400, 1000 are nu = 1e-8, 2.5e-9,
# 1e-9 m^2/s. t_end and the output interval are the case's own rule ('auto': max(2, 1.5 sqrt(Re))
# l/U, i.e. 15, 30 and 47.4 l/U; a snapshot every 0.1 l/U). Every check runs the shared defaults.
GHIA_SETUPS = {100: {"nu": 1e-8}, 400: {"nu": 2.5e-9}, 1000: {"nu": 1e-9}}


def centres_after(t0):
    """The vortex centre (x/l, y/l) of every snapshot at t >= t0 (profiles.nc)."""
    def figure(run):
        prof = run.profiles()
        later = prof.time.values >= t0
        return [(float(x), float(y)) for x, y in zip(prof.vortex_x.values[later], prof.vortex_y.values[later])]
    return figure


def centre_last_crossing(run):
    """Mean of the snapshots' vortex centres over the last l/U (the summary's ``vortex_centre``
    averages over half a viscous time, which at Re = 1000 is longer than the run)."""
    prof = run.profiles()
    p = run.summary["parameters"]
    later = prof.time.values >= prof.time.values[-1] - p["length"] / abs(p["lid_velocity"]) - 1e-9
    return float(prof.vortex_x.values[later].mean()), float(prof.vortex_y.values[later].mean())


def _density(name, setup, quick=False):
    return declare(name, lambda run: run.summary["density_range"], "fluid density range / rho0 (the run "
                 "succeeding: no fluid particle left)", (0.97, 1.03), "wcsph's target", Target("range"),
                 setup=setup, quick=quick)


def _ghia_checks(re, n, target):
    setup = {**GHIA_SETUPS[re], "resolution": n}
    tag = f"re{re}_{n}"
    return (
        declare(f"{tag}_ghia_mean", lambda run: run.figures["ghia_error_mean"],
              "max |u - Ghia|, |v - Ghia| / U, centre lines averaged over the last l/U", 0.0, GHIA,
              Target("max", target), setup=setup, plots=_PLOTS),
        declare(f"{tag}_ghia_last", lambda run: run.figures["ghia_error_last"],
              "max |u - Ghia|, |v - Ghia| / U, last snapshot (1.5 x the mean's target)", 0.0, GHIA,
              Target("max", 1.5 * target), setup=setup),
        declare(f"{tag}_reference_mean", lambda run: run.figures["reference_error_mean"],
              "max |u - u_ref|, |v - v_ref| / U at Ghia's points, centre lines averaged over the "
              "last l/U (Ghia's own 129^2 solution is up to 0.009 / 0.018 from it at Re = 100 / 1000)",
              0.0, REFERENCE, Target("max", target), setup=setup),
        _density(f"{tag}_density", setup),
    )


VALIDATION = (
    declare("re1_40", lambda run: run.figures["vortex_centre"],
          "vortex centre (x/l, y/l), stream function averaged over the last half viscous time",
          (0.50, 0.765), RE1, Target("abs", 0.01), quick=True, plots=_PLOTS),
    _density("re1_40_density", {}, quick=True),
    declare("re1_40_every", centres_after(1.0), "vortex centre (x/l, y/l) of each snapshot at t >= 1 s",
          (0.50, 0.765), RE1, Target("abs", 0.01, every=True)),
    declare("re1_80_every", centres_after(1.0), "vortex centre (x/l, y/l) of each snapshot at t >= 1 s",
          (0.50, 0.765), RE1, Target("abs", 0.005, every=True), setup={"resolution": 80}, plots=_PLOTS),
    *_ghia_checks(100, 50, 0.010),
    *_ghia_checks(100, 100, 0.006),
    *_ghia_checks(400, 100, 0.015),
    *_ghia_checks(1000, 100, 0.025),
    declare("re1000_200_vortex", centre_last_crossing,
          "primary vortex centre (x/l, y/l), snapshots' centres averaged over the last l/U",
          VORTEX_CENTRE_GHIA[1000], GHIA, Target("abs", 0.01),
          setup={**GHIA_SETUPS[1000], "resolution": 200}, plots=_PLOTS),
    _density("re1000_200_density", {**GHIA_SETUPS[1000], "resolution": 200}),
)
