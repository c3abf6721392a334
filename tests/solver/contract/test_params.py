"""The parameter table: one gate for the CLI, TOML files and the service, with clear refusals."""
import subprocess
import sys

import pytest

from solver.cases.registry import get_case
from solver.contract.config import resolve as resolve_config
from solver.contract.errors import ParameterError
from solver.contract.params import load_toml, parse_assignments


def case_table(case):
    return get_case(case).table()


def resolve(case, overrides=None):
    """Every parameter of the case (the gate's checked values)."""
    return dict(resolve_config(case, overrides).params)

REQUIRED = ["length", "nu", "rho0", "resolution", "t_end", "output_interval", "max_steps",
            "sound_speed", "cfl", "kernel", "h_over_dx", "density", "viscosity", "alpha", "boundary",
            "wall_velocity", "variable_h"]


@pytest.mark.parametrize("case,extra", [("cavity", ["lid_velocity"]),
                                        ("poiseuille", ["body_force", "periodic_particles"]),
    ("couette", ["plate_velocity", "periodic_particles"])])
def test_each_case_has_the_documented_parameters(case, extra):
    rows = {p.name: p for p in case_table(case)}
    for name in REQUIRED + extra:
        assert name in rows
        assert rows[name].doc and rows[name].allowed()


def test_defaults_are_the_papers_set_ups():
    cav, poi = resolve("cavity"), resolve("poiseuille")
    assert (cav["length"], cav["lid_velocity"], cav["nu"], cav["resolution"]) == (1e-3, 1e-3, 1e-6, 40)
    assert (poi["body_force"], poi["resolution"], poi["periodic_particles"]) == (2e-4, 40, 20)
    assert cav["t_end"] > 1.0  # past one viscous time l^2/nu


def test_unknown_key_is_refused_with_the_allowed_keys():
    with pytest.raises(ParameterError) as err:
        resolve("cavity", {"lid_speed": 1.0})
    assert err.value.key == "lid_speed" and "lid_velocity" in str(err.value)


def test_case_only_key_is_refused_for_the_other_case():
    with pytest.raises(ParameterError, match="body_force"):
        resolve("cavity", {"body_force": 1e-4})


@pytest.mark.parametrize("key,value", [("resolution", 2), ("cfl", 0.0), ("cfl", 1.5), ("nu", -1.0),
                                       ("kernel", "gauss"), ("h_over_dx", float("nan"))])
def test_out_of_range_values_name_key_value_and_range(key, value):
    with pytest.raises(ParameterError) as err:
        resolve("cavity", {key: value})
    assert err.value.key == key and repr(value) in str(err.value) and "allowed" in str(err.value)


@pytest.mark.parametrize("key,value", [("resolution", 40.5), ("resolution", "40"), ("nu", "1e-6"),
                                       ("variable_h", 1), ("resolution", True)])
def test_wrong_types_are_refused(key, value):
    with pytest.raises(ParameterError, match="expected"):
        resolve("cavity", {key: value})


def test_command_line_values_are_typed():
    got = parse_assignments(get_case("poiseuille"), ["resolution=20", "nu=2e-6", "variable_h=true",
                                           "sound_speed=auto", "kernel=wendland_c2"])
    assert got == {"resolution": 20, "nu": 2e-6, "variable_h": True, "sound_speed": "auto",
                   "kernel": "wendland_c2"}
    with pytest.raises(ParameterError, match="resolution"):
        parse_assignments(get_case("poiseuille"), ["resolution=many"])


def test_toml_config_is_a_flat_table(tmp_path):
    path = tmp_path / "case.toml"
    path.write_text('resolution = 20\nkernel = "wendland_c2"\n')
    assert resolve("cavity", load_toml(path))["kernel"] == "wendland_c2"
    path.write_text("[numerics]\ncfl = 0.2\n")
    with pytest.raises(ParameterError, match="nested"):
        load_toml(path)


def test_output_interval_cannot_exceed_t_end():
    with pytest.raises(ParameterError, match="output_interval"):
        resolve("cavity", {"t_end": 0.1, "output_interval": 0.2})


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "wcsph", *args], capture_output=True,
                          text=True, timeout=120, cwd=cwd)


def test_cli_refuses_bad_input_before_running(tmp_path):
    out = tmp_path / "out"
    res = _cli("run", "cavity", "--out", str(out), "--set", "resolution=1")
    assert res.returncode == 2
    assert "resolution" in res.stderr and "Traceback" not in res.stderr
    assert not out.exists()
    res = _cli("run", "nosuchcase", "--out", str(out))
    assert res.returncode == 2 and "cavity" in res.stderr


def test_cli_prints_the_table():
    res = _cli("params", "poiseuille")
    assert res.returncode == 0
    assert "body_force" in res.stdout and "m/s^2" in res.stdout and "lid_velocity" not in res.stdout
