"""What one evaluation of the right-hand side runs, in order, as data: ``steps(scheme)``.

Each ``Step`` is a pass over the rows (or a halo refresh of some columns) with what it computes,
where it is and the equation it applies; the force pass lists its ``Term`` s, the pair terms of
solver/numerics/physics/ that are on. Scheme.steps() returns this list, Scheme.describe() prints it and
Scheme.bind() binds exactly these steps (by name) and builds the force pass's options from these
terms, so that the description and what runs cannot disagree. Consecutive steps of one phase are
timed together.

A new pair term: its function in solver/numerics/physics/, its ``Term`` row below (with the condition that
turns it on), its ForceOptions field and its call in the force pass (rates.py).
"""
from dataclasses import dataclass

from solver.numerics.physics import density_diffusion


@dataclass(frozen=True)
class Term:
    name: str    # the ForceOptions field it sets (or a fixed part of the pass)
    where: str   # its module
    source: str  # its equation and reference


@dataclass(frozen=True)
class Step:
    name: str              # what Scheme.bind binds
    phase: str             # the phase timer's name (solver/contract/phases.py)
    computes: str          # what it writes
    where: str             # its module
    source: str = ""       # its equation and reference
    columns: tuple = ()    # a halo refresh: the columns it refreshes
    terms: tuple = ()      # the force pass: its pair terms


def halo(*columns):
    return Step("halo", "halo", "halo rows of " + ", ".join(columns), "halo.py / parallel/strips.py",
                columns=columns)


SUMMATION = Step("summation", "summation", "rho of fluid rows", "density_passes.py",
                 "rho_a = sum_b m_b W_ab (paper eq. 7)")
SMOOTHING_LENGTH = Step("smoothing_length", "pressure", "h", "scheme.py",
                        "h_a = h0 (rho0/rho_a)^(1/d) (paper eq. 6)")
PRESSURE = Step("pressure", "pressure", "p of every row", "physics/eos.py", "Tait, paper eq. 15")
WALL_EXTRAPOLATION = Step("wall_extrapolation", "wall_state", "v_visc of the walls (and their p)",
                          "wall_pass.py", "Adami, Hu & Adams 2012, eqs. 22 and 27")
PRESCRIBED_VELOCITY = Step("prescribed_velocity", "wall_state",
                           "v_visc = v (fluid), the prescribed velocity (walls)", "physics/walls.py")
WALL_DENSITY = Step("wall_density", "wall_state", "rho of the walls from their p", "physics/eos.py",
                    "the Tait inverse")
RENORMALISATION = Step("renormalisation", "renormalisation", "L and <grad rho>^L, each pair's F_ab",
                       "prepass.py", "Randles & Libersky 1996; Antuono et al. 2010, eqs. 5-6")
RELAXATION = Step("relaxation", "forces", "drho of the dynamic walls", "physics/walls.py",
                  "-(rho_w - rho0)/tau")
TRANSPORT = Step("transport", "transport", "a^b, extra stress and drho", "transport_pass.py",
                 "Adami, Hu & Adams 2013, eqs. 5, 8, 13")

CONTINUITY = Term("continuity", "physics/continuity.py", "paper eq. 8 (Monaghan 1992)")
RENORMALISED = Term("renormalised", "physics/continuity.py",
                    "rho_a sum_b V_b v_ab . L_a grad_a W_ab (Randles & Libersky 1996)")
DIFFUSION = {density_diffusion.MOLTENI: Term("diffusion", "physics/density_diffusion.py",
                                             "Molteni & Colagrossi 2009, eq. 8"),
             density_diffusion.ANTUONO: Term("diffusion", "physics/density_diffusion.py",
                                             "Antuono et al. 2010, eqs. 5-6")}
WALL_DIFFUSION = Term("wall_diffusion", "physics/density_diffusion.py",
                      "Molteni's flux over fluid-dynamic-wall pairs (Fourtakas et al. 2019)")
PRESSURE_GRADIENT = Term("pressure_gradient", "physics/momentum.py", "paper eqs. 9-10")
ARTIFICIAL = Term("artificial", "physics/viscosity.py", "Monaghan 1992, paper eqs. 11-13")
LAMINAR = Term("laminar", "physics/viscosity.py", "Morris, Fox & Zhu 1997, paper eq. 14")
REPULSIVE = Term("repulsive", "physics/walls.py", "Monaghan 1994; Monaghan & Kos 1999")
BODY_FORCE = Term("body_force", "rates.py", "the case's force per unit mass")
SHIFT_SUMS = Term("shift_sums", "physics/shifting.py",
                  "Skillen et al. 2013, eq. 13 or Sun et al. 2017, eq. 7 (the step's second evaluation)")
SHIFT_DENSITY = Term("shift_density", "physics/gradients.py", "grad rho for the shift's correction")


# every Term declared here (what ForceOptions' switches are matched against, Scheme._bind_forces)
TERM_NAMES = frozenset(t.name for t in (*globals().values(), *DIFFUSION.values())
                       if isinstance(t, Term))


def force_terms(scheme):
    """The force pass's terms that are on for ``scheme``, in the pass's order."""
    terms = [RENORMALISED if scheme.renormalised else CONTINUITY]
    if scheme.diffusion != density_diffusion.NONE:
        terms.append(DIFFUSION[scheme.diffusion])
        if scheme.walls.diffuses(True):
            terms.append(WALL_DIFFUSION)
    terms.append(PRESSURE_GRADIENT)
    if scheme.artificial:
        terms.append(ARTIFICIAL)
    if scheme.laminar:
        terms.append(LAMINAR)
    if scheme.walls.repulsive:
        terms.append(REPULSIVE)
    terms.append(BODY_FORCE)
    if scheme.shifting > 0.0:
        terms.append(SHIFT_SUMS)
        if scheme.shift_density_gradient:
            terms.append(SHIFT_DENSITY)
    return tuple(terms)


def steps(scheme):
    """The ordered steps of one evaluation of ``scheme`` (solver.numerics.scheme.Scheme)."""
    walls = scheme.walls
    out = [halo("x", "v", "rho")]
    if scheme.summation:
        out += [SUMMATION, halo("rho")]
    if scheme.variable_h:
        out.append(SMOOTHING_LENGTH)
    out.append(PRESSURE)
    if walls.extrapolates:
        out.append(WALL_EXTRAPOLATION)
    if not walls.extrapolates_velocity:
        out.append(PRESCRIBED_VELOCITY)
    if walls.sets_density:
        out.append(WALL_DENSITY)
    # the columns the wall state made stale go with the next exchange that can carry them
    stale = (("v_visc", "p", "rho") if walls.sets_density else ("v_visc",)) if walls.extrapolates else ()
    if scheme.needs_renormalisation:
        if walls.sets_density:  # the pre-pass reads the halo's (extrapolated wall) density
            out.append(halo(*stale))
            stale = ()
        out += [RENORMALISATION, halo(*stale, "renorm")]
    elif stale:
        out.append(halo(*stale))
    out.append(Step("forces", "forces", "acc and drho of every row, max |mu_ab| and max |a|", "rates.py",
                    "one fused pass over the half lists", terms=force_terms(scheme)))
    if walls.relax_rate > 0.0:
        out.append(RELAXATION)
    if scheme.transport is not None:
        out.append(TRANSPORT)
    return out


def describe(step_list):
    """The steps as text, one a line (the force pass's terms indented below it)."""
    lines = []
    for n, step in enumerate(step_list, 1):
        source = f"  ({step.source})" if step.source else ""
        lines.append(f"{n:2d}. {step.computes:<52} {step.where}{source}")
        lines += [f"      {t.name:<18} {t.where}  ({t.source})" for t in step.terms]
    return "\n".join(lines)
