"""The scheme's pair passes are bound to the model's rows once per rebuild (Scheme.bind): the
binding must follow the rows a rebuild makes, and a bound evaluation must give what a fresh
binding gives."""
import numpy as np
import pytest

from solver.contract.config import resolve
from solver.numerics.setup import build


def rates_of(model, shift_sums=False):
    limits = model.evaluate(shift_sums)
    return limits, model.acc[:model.n_own].copy(), model.drho[:model.n_own].copy()


@pytest.mark.parametrize("overrides", [{}, {"wall_pressure": "extrapolated"},
                                       {"continuity_form": "plain", "density_diffusion": "none"}])
def test_a_rebuild_rebinds_the_passes_to_its_new_rows(overrides):
    model = build(resolve("cavity", {"resolution": 12, **overrides}))
    rates_of(model)
    old = model.passes
    fluid = model.fluid
    model.p.x[:model.n_own][fluid] += 0.3 * model.scheme.dx * np.sin(np.arange(fluid.sum()))[:, None]
    model.rebuild()  # new rows (in cell order), new arrays
    assert model.passes is None
    bound = rates_of(model, shift_sums=True)
    assert model.passes is not old
    model.passes = None  # a fresh binding, made for this very evaluation
    fresh = rates_of(model, shift_sums=True)
    assert bound[0] == fresh[0]
    assert np.array_equal(bound[1], fresh[1]) and np.array_equal(bound[2], fresh[2])
    assert np.abs(bound[1]).max() > 0.0  # the rates were written into the model's own columns


@pytest.mark.parametrize("overrides", [{}, {"resolution": 20, "nu": 1e-8},
                                       {"density_diffusion": "molteni"},
                                       {"continuity_form": "plain"},
                                       {"wall_pressure": "extrapolated"}])
def test_the_force_pass_on_the_prepass_kernel_factors_is_bitwise_its_own(overrides):
    """With the renormalisation pre-pass, the force pass reads each pair's kernel factor from it
    (model.pair_f) instead of computing it: the rates (and the shifting sums) are bitwise those
    it computes alone."""
    model = build(resolve("cavity", {"resolution": 16, **overrides}))
    assert model.scheme.keeps_pair_factors and model.pair_f is not None
    cached = rates_of(model, shift_sums=True), model.shift_grad.copy()
    model.pair_f, model.passes = None, None  # the force pass computes its own factors
    alone = rates_of(model, shift_sums=True), model.shift_grad.copy()
    assert cached[0][0] == alone[0][0]
    assert np.array_equal(cached[0][1], alone[0][1]) and np.array_equal(cached[0][2], alone[0][2])
    assert np.array_equal(cached[1], alone[1])


@pytest.mark.parametrize("overrides", [
    {"boundary": "repulsive"},  # the pre-pass skips the fluid-wall pairs that the force pass takes
    {"continuity_form": "plain", "density_diffusion": "molteni"},  # no pre-pass at all
])
def test_without_the_prepass_over_the_same_pairs_the_force_pass_computes_its_factors(overrides):
    model = build(resolve("cavity", {"resolution": 12, **overrides}))
    assert not model.scheme.keeps_pair_factors and model.pair_f is None
    assert np.isfinite(model.evaluate()).all()


ON = {"wall_diffusion": True}


@pytest.mark.parametrize("overrides, diffuses", [
    ({}, False),  # off by default
    (ON, True),
    ({**ON, "density_diffusion": "none"}, False),
    ({**ON, "density_diffusion": "molteni"}, True),
    ({**ON, "wall_pressure": "extrapolated"}, False),  # each evaluation sets the walls' density
    ({**ON, "boundary": "repulsive"}, False),          # repulsive walls carry no density
])
def test_the_diffusion_reaches_dynamic_walls_only(overrides, diffuses):
    """``wall_diffusion`` acts where a wall row's density is integrated: the dynamic boundary with
    a density diffusion on; the force pass lists (and so binds) the term exactly then."""
    scheme = build(resolve("cavity", {"resolution": 8, **overrides})).scheme
    listed = {t.name for step in scheme.steps() for t in step.terms}
    assert ("wall_diffusion" in listed) is diffuses


@pytest.mark.parametrize("overrides, relaxes", [
    ({}, True),  # on by default
    ({"wall_relaxation": 0.0}, False),
    ({"wall_relaxation": 1.0, "wall_pressure": "extrapolated"}, False),  # set by each evaluation
    ({"wall_relaxation": 1.0, "boundary": "repulsive"}, False),
])
def test_the_relaxation_reaches_dynamic_walls_only(overrides, relaxes):
    scheme = build(resolve("cavity", {"resolution": 8, **overrides})).scheme
    assert (scheme.walls.relax_rate > 0.0) is relaxes
    assert ("relaxation" in [step.name for step in scheme.steps()]) is relaxes


OPTION_SETS = [{}, {"wall_pressure": "extrapolated"}, {"boundary": "repulsive"},
               {"density": "summation", "variable_h": True, "wall_velocity": "prescribed"},
               {"continuity_form": "plain", "density_diffusion": "molteni", "viscosity": "both",
                "shift_density": "gradient", "wall_diffusion": True},
               {"transport_velocity": True, "density_diffusion": "none", "wall_relaxation": 0.0}]


@pytest.mark.parametrize("overrides", OPTION_SETS)
def test_the_bound_steps_are_the_listed_steps(overrides):
    """Scheme.bind binds exactly the steps of Scheme.steps(), in their order, and the force pass's
    options are those of its listed terms; describe() names every step and term."""
    model = build(resolve("cavity", {"resolution": 8, **overrides}))
    model.evaluate()
    listed = model.scheme.steps()
    assert model.passes.steps == listed and len(model.passes.calls) == len(listed)
    forces = [step for step in listed if step.name == "forces"]
    assert len(forces) == 1
    names = {t.name for t in forces[0].terms}
    scheme = model.scheme
    assert ("laminar" in names) is scheme.laminar and ("artificial" in names) is scheme.artificial
    assert ("repulsive" in names) is scheme.walls.repulsive
    assert ("renormalised" in names) is scheme.renormalised
    assert ("diffusion" in names) is (scheme.diffusion != 0)
    text = scheme.describe()
    assert all(step.computes in text for step in listed)
    assert all(term.where in text for term in forces[0].terms)
    halo = [step.columns for step in listed if step.name == "halo"]
    assert halo[0] == ("x", "v", "rho")
    if scheme.needs_renormalisation:
        assert "renorm" in halo[-1] and [s.name for s in listed].index("renormalisation") < \
            [s.name for s in listed].index("forces")


@pytest.mark.parametrize("overrides, rules", [
    ({}, dict(extrapolates_velocity=True, sets_density=False, integrates_density=True, dynamic=True)),
    ({"wall_pressure": "extrapolated"},
     dict(extrapolates_velocity=True, sets_density=True, integrates_density=False, dynamic=False)),
    ({"wall_velocity": "prescribed"},
     dict(extrapolates_velocity=False, sets_density=False, integrates_density=True, dynamic=True)),
    ({"boundary": "repulsive", "wall_pressure": "extrapolated"},
     dict(extrapolates_velocity=False, sets_density=False, integrates_density=True, dynamic=False)),
])
def test_the_wall_model_owns_its_rules(overrides, rules):
    walls = build(resolve("cavity", {"resolution": 8, **overrides})).scheme.walls
    assert {name: getattr(walls, name) for name in rules} == rules
    assert walls.density_min(1000.0) == -np.inf
    assert (walls.unstable_with_pec() is None) is (not walls.repulsive)
