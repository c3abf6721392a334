"""The figures a person looks at after a run (as the paper's Figs. 4-6 and 9-11).

``make_figures(case, fields, profiles, params)`` returns {file name: matplotlib Figure}; the caller
(``solver.output``) saves them atomically. Inputs are the fields.nc and profiles.nc Datasets.

Cavity:
- ``cavity_centrelines.png``: u/U on x = l/2 against y/l, and v/U on y = l/2 against x/l, at the last
  output time; Ghia et al. (1982)'s points when Re matches one of their tables; the computed and the
  reference vortex centres listed in the legend.
- ``cavity_velocity.png``: speed |v|/U as a colour map with streamlines at the last output time, the
  computed vortex centre and the reference ones (Re = 1 sources, or Ghia's) marked.
Poiseuille:
- ``poiseuille_profiles.png``: layer-mean u(y) as points and the exact solution as lines, at each
  selected output time (every time when there are at most 8, else those nearest the paper's 0.05,
  0.1, 0.5 and 1 s and the last one).
- ``poiseuille_error.png``: |u - u_exact| / v0 across the channel at the same times.
"""
import matplotlib

matplotlib.use("Agg")  # files only, no display: must precede pyplot

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from solver.cases import cavity, poiseuille  # noqa: E402
from solver.profiles import is_re1  # noqa: E402

MAX_ALL_TIMES = 8


def _percent(fraction):
    """A relative error as a percentage with 3 significant digits (tiny errors stay visible)."""
    return f"{100.0 * float(fraction):.3g} %"


def make_figures(case, fields, profiles, params):
    """{png file name: Figure} for ``case``."""
    if case == "cavity":
        return {"cavity_centrelines.png": cavity_centrelines(profiles, params),
                "cavity_velocity.png": cavity_velocity(fields, profiles, params)}
    if case == "poiseuille":
        times = selected_times(profiles["time"].values)
        return {"poiseuille_profiles.png": poiseuille_profiles(profiles, params, times),
                "poiseuille_error.png": poiseuille_error(profiles, times)}
    raise ValueError(f"no figures defined for case {case!r}")


def reference_centres(profiles, params):
    """[(label, (x/l, y/l))] of the reference vortex centres that apply at this run's Re."""
    refs = []
    if is_re1(params):
        refs += [(f"{name}, Re=1", xy) for name, xy in cavity.VORTEX_CENTRE_RE1.items()]
    if "ghia_vortex_centre" in profiles.attrs:
        refs.append((f"Ghia et al. (1982), Re={profiles.attrs['ghia_re']}",
                     tuple(profiles.attrs["ghia_vortex_centre"])))
    return refs


def _centre_text(profiles, params):
    last = profiles.isel(time=-1)
    lines = [f"SPH: ({float(last.vortex_x):.4f}, {float(last.vortex_y):.4f})"]
    lines += [f"{label}: ({x:.4f}, {y:.4f})" for label, (x, y) in reference_centres(profiles, params)]
    return "vortex centre (x/l, y/l)\n" + "\n".join(lines)


def cavity_centrelines(profiles, params):
    last = profiles.isel(time=-1)
    t = float(last.time)
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 5), constrained_layout=True)
    left.plot(last.u, last.y_line, "-", label="SPH")
    right.plot(last.x_line, last.v, "-", label="SPH")
    if "ghia_u" in profiles:
        re = profiles.attrs["ghia_re"]
        left.plot(profiles.ghia_u, profiles.ghia_y, "o", mfc="none", label=f"Ghia et al. (1982), Re={re}")
        right.plot(profiles.ghia_x, profiles.ghia_v, "o", mfc="none", label=f"Ghia et al. (1982), Re={re}")
    left.set(xlabel="u / U (1)", ylabel="y / l (1)", title="u on the vertical centre line x = l/2")
    right.set(xlabel="x / l (1)", ylabel="v / U (1)", title="v on the horizontal centre line y = l/2")
    left.legend(loc="lower right", title=_centre_text(profiles, params), fontsize=8, title_fontsize=8)
    right.legend(loc="lower left", fontsize=8)
    for ax in (left, right):
        ax.grid(alpha=0.3)
    fig.suptitle(f"Lid-driven cavity, Re = {profiles.attrs['reynolds']:.4g}, t = {t:.4g} s")
    return fig


def cavity_velocity(fields, profiles, params):
    length, lid = params["length"], params["lid_velocity"]
    last = fields.isel(time=-1)
    x, y = last.x.values / length, last.y.values / length
    u = np.nan_to_num(last.u.values) / lid
    v = np.nan_to_num(last.v.values) / lid
    speed = np.hypot(u, v)
    fig, ax = plt.subplots(figsize=(7, 6), constrained_layout=True)
    mesh = ax.pcolormesh(x, y, speed, shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label="speed / U (1)")
    ax.streamplot(x, y, u, v, color="white", linewidth=0.7, density=1.2)
    centre = profiles.isel(time=-1)
    ax.plot(float(centre.vortex_x), float(centre.vortex_y), "r+", ms=14, mew=2,
            label=f"SPH ({float(centre.vortex_x):.3f}, {float(centre.vortex_y):.3f})")
    for (label, (xr, yr)), marker in zip(reference_centres(profiles, params), "xsd^v"):
        ax.plot(xr, yr, marker, color="orange", mfc="none", ms=9, label=f"{label} ({xr:.3f}, {yr:.3f})")
    ax.set(xlim=(0, 1), ylim=(0, 1), aspect="equal", xlabel="x / l (1)", ylabel="y / l (1)",
           title=f"Cavity velocity, Re = {profiles.attrs['reynolds']:.4g}, "
                 f"t = {float(last.time):.4g} s (vortex centres marked)")
    ax.legend(loc="lower center", fontsize=7, framealpha=0.8)
    return fig


def selected_times(times):
    """Indices of the times to draw: all when few, else nearest the paper's times and the last."""
    times = np.asarray(times)
    if len(times) <= MAX_ALL_TIMES:
        return list(range(len(times)))
    wanted = [int(np.argmin(np.abs(times - t))) for t in poiseuille.PROFILE_TIMES if t <= times[-1]]
    return sorted(set(wanted) | {len(times) - 1})


def poiseuille_profiles(profiles, params, indices):
    length = params["length"]
    y_line = np.linspace(0.0, length, 201)
    fig, ax = plt.subplots(figsize=(8, 5.5), constrained_layout=True)
    colours = plt.cm.viridis(np.linspace(0, 0.9, len(indices)))
    for colour, k in zip(colours, indices):
        frame = profiles.isel(time=k)
        t = float(frame.time)
        exact = poiseuille.exact_u(y_line, t, params["body_force"], params["nu"], length)
        ax.plot(y_line, exact, "-", color=colour, lw=1, label=f"exact, t = {t:.3g} s")
        ax.plot(frame.y_mean, frame.u, "o", color=colour, ms=4, mfc="none",
                label=f"SPH, t = {t:.3g} s (max error {_percent(frame.max_error)} of v0)")
    ax.set(xlabel="y (m)", ylabel="u (m/s)",
           title=f"Poiseuille flow: layer-mean u(y) against the exact solution "
                 f"(v0 = {profiles.attrs['peak_velocity_v0']:.3g} m/s)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    return fig


def poiseuille_error(profiles, indices):
    v0 = profiles.attrs["peak_velocity_v0"]
    fig, ax = plt.subplots(figsize=(8, 5), constrained_layout=True)
    colours = plt.cm.viridis(np.linspace(0, 0.9, len(indices)))
    for colour, k in zip(colours, indices):
        frame = profiles.isel(time=k)
        error = np.abs(frame.u - frame.u_exact) / v0
        ax.plot(frame.y_mean, error, "o-", color=colour, ms=3, lw=1,
                label=f"t = {float(frame.time):.3g} s (max {_percent(frame.max_error)})")
    ax.set(xlabel="y (m)", ylabel="|u - u_exact| / v0 (1)",
           title="Poiseuille flow: velocity error across the channel")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig
