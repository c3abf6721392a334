"""A job spec accepts exactly what the solver's parameter table accepts, plus the service's limits."""
import tomllib

import pytest

from jobs.spec import JobSpec, Limits, estimate_particles
from solver.params import ParameterError, resolve


def test_a_valid_spec_keeps_only_the_overrides_and_the_ranks():
    spec = JobSpec.build("poiseuille", {"resolution": 10, "t_end": 0.05}, ranks=2)
    assert spec.parameters == {"resolution": 10, "t_end": 0.05}
    assert spec.ranks == 2
    assert spec.resolved() == resolve("poiseuille", {"resolution": 10, "t_end": 0.05})


def test_the_default_is_two_ranks():
    assert JobSpec.build("cavity").ranks == 2


def test_the_toml_file_reads_back_as_the_same_overrides():
    params = {"resolution": 10, "t_end": 0.05, "nu": 1e-6, "kernel": "wendland_c2",
              "variable_h": True, "sound_speed": "auto"}
    spec = JobSpec.build("poiseuille", params)
    assert tomllib.loads(spec.to_toml()) == params


@pytest.mark.parametrize("case, params, key, words", [
    ("sloshing", {}, "case", "unknown case"),
    ("cavity", {"body_force": 1.0}, "body_force", "unknown parameter"),
    ("cavity", {"resolution": "ten"}, "resolution", "expected int"),
    ("cavity", {"resolution": 10.5}, "resolution", "expected int"),
    ("cavity", {"resolution": 3}, "resolution", "out of range"),
    ("cavity", {"kernel": "gaussian"}, "kernel", "gaussian"),
])
def test_bad_parameters_name_the_offending_key(case, params, key, words):
    with pytest.raises(ParameterError) as caught:
        JobSpec.build(case, params)
    assert caught.value.key == key
    assert words in str(caught.value)


@pytest.mark.parametrize("ranks", [0, 5, "2", True, 2.0])
def test_ranks_must_be_an_int_within_the_limit(ranks):
    with pytest.raises(ParameterError) as caught:
        JobSpec.build("cavity", {}, ranks=ranks, limits=Limits(max_ranks=4))
    assert caught.value.key == "ranks"


def test_particles_are_estimated_with_three_wall_layers_on_each_side():
    assert estimate_particles("cavity", {"resolution": 40}) == 46 * 46
    assert estimate_particles("poiseuille", {"resolution": 10, "periodic_particles": 4}) == 4 * 16


def test_a_job_with_too_many_particles_is_refused():
    with pytest.raises(ParameterError, match="too many particles") as caught:
        JobSpec.build("cavity", {"resolution": 100}, limits=Limits(max_particles=10_000))
    assert caught.value.key == "resolution"


def test_the_step_limit_caps_an_unlimited_job_and_refuses_a_larger_one():
    limits = Limits(max_steps=1000)
    assert JobSpec.build("cavity", {}, limits=limits).parameters == {"max_steps": 1000}
    assert JobSpec.build("cavity", {"max_steps": 10}, limits=limits).parameters == {"max_steps": 10}
    with pytest.raises(ParameterError) as caught:
        JobSpec.build("cavity", {"max_steps": 5000}, limits=limits)
    assert caught.value.key == "max_steps"
