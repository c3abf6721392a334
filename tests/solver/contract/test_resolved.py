"""A resolved configuration (solver/contract/resolved.py) is written once and loaded as it is: the same run,
nothing derived again, and every bad file refused naming its key."""
import json
import subprocess
import sys
import tomllib
from pathlib import Path

import h5py
import numpy as np
import pytest

import wcsph
from solver.contract import resolved
from solver.cases.base import Case
from solver.cases.registry import names
from solver.contract.config import resolve
from solver.contract.errors import ParameterError

ROOT = Path(__file__).resolve().parents[3]
SHORT = {"resolution": 10, "t_end": 0.05, "output_interval": 0.05, "max_steps": 20}


def table(run):
    return tomllib.loads(resolved.dumps(run))


@pytest.mark.parametrize("case", names())
def test_every_case_reads_back_as_the_same_run(case):
    run = resolve(case, ranks=1)
    assert resolved.from_table(table(run), 1) == run


def test_loading_derives_nothing(monkeypatch):
    text = table(resolve("cavity", {"sound_speed": "auto", "integrator": "auto"}))
    for name in ("spacing", "domain", "estimate", "scales", "run_times", "viscous_pressure_scale"):
        monkeypatch.setattr(Case, name, lambda *args, **kwargs: pytest.fail("derived again"))
    monkeypatch.setattr("solver.contract.config.resolve", lambda *args, **kwargs: pytest.fail("resolved again"))
    assert resolved.from_table(text, 2).ranks == 2


@pytest.mark.parametrize("change, key, words", [
    (lambda t: t.update(format="something else"), "format", "not a resolved configuration"),
    (lambda t: t["parameters"].pop("nu"), "nu", "missing"),
    (lambda t: t["parameters"].update(sound_speed="auto"), "sound_speed", "not resolved"),
    (lambda t: t["parameters"].update(cfl=-1.0), "cfl", "out of range"),
    (lambda t: t["parameters"].update(wind=1.0), "wind", "unknown parameter"),
    (lambda t: t["parameters"].update(boundary="repulsive", integrator="pec"), "integrator", "not allowed"),
    (lambda t: t["derived"].pop("c0"), "c0", "missing"),
    (lambda t: t["derived"].update(particles=1.5), "particles", "expected int"),
    (lambda t: t.update(case="poiseuille"), "case", "not its source's"),
])
def test_a_bad_file_is_refused_naming_the_key(change, key, words):
    text = table(resolve("cavity"))
    change(text)
    with pytest.raises(ParameterError) as caught:
        resolved.from_table(text, 1)
    assert caught.value.key == key and words in str(caught.value)


def test_more_ranks_than_the_strips_allow_are_refused():
    text = table(resolve("poiseuille", {"periodic_particles": 4}))
    with pytest.raises(ParameterError, match="too many MPI ranks"):
        resolved.from_table(text, 2)


def test_the_command_line_takes_no_set_and_no_other_case_with_a_resolved_file(tmp_path, capsys):
    config = tmp_path / "run.toml"
    config.write_text(resolved.dumps(resolve("poiseuille", SHORT)))
    assert wcsph.main(["run", "--config", str(config), "--set", "nu=1e-5", "--out", str(tmp_path)]) == 2
    assert "parameter 'set'" in capsys.readouterr().err
    assert wcsph.main(["run", "cavity", "--config", str(config), "--out", str(tmp_path)]) == 2
    assert "another case" in capsys.readouterr().err


def test_a_run_from_its_resolved_file_is_the_run_from_the_command_line(tmp_path):
    config = tmp_path / "run.toml"
    config.write_text(resolved.dumps(resolve("poiseuille", SHORT)))
    runs = {"file": ["--config", str(config)], "set": ["poiseuille", *[f"--set={k}={v}" for k, v in SHORT.items()]]}
    for name, args in runs.items():
        subprocess.run([sys.executable, "-m", "wcsph", "run", *args, "--out", str(tmp_path / name), "--quiet"],
                       cwd=ROOT, check=True, capture_output=True)
    summaries = [json.loads((tmp_path / name / "summary.json").read_text()) for name in runs]
    assert summaries[0]["parameters"] == summaries[1]["parameters"]
    assert summaries[0]["steps"] == summaries[1]["steps"] == SHORT["max_steps"]
    last = sorted((tmp_path / "file" / "particles").glob("*.h5"))[-1].name
    with h5py.File(tmp_path / "file" / "particles" / last) as a, \
            h5py.File(tmp_path / "set" / "particles" / last) as b:
        for field in ("x", "v", "rho", "p"):
            if field in a:
                assert np.array_equal(a[field][...], b[field][...])
