"""Start-up Couette flow against the exact series solution (wcsph's target: 0.5 % of U).

Error: max over particle layers of |layer-mean u - exact| / U (profiles.nc ``max_error``), at every
output time to t = 1 s, 40 particles across. The targets are the case's declared checks
(``VALIDATION`` in solver/cases/couette.py, what `wcsph validate` judges).
"""
import pytest

from solver.validation.runner import judge_runs

pytestmark = pytest.mark.slow


def test_default_set_up_within_half_a_percent_at_every_output_time(run):
    r = run("couette")
    assert r.result.state == "succeeded", r.result.message
    prof = r.profiles()
    errors = prof.max_error.values
    print(f"couette 40 across: max error {errors.max():.4%} (at t = "
          f"{float(prof.time[errors.argmax()]):.3g} s), at t = 1 s {errors[-1]:.4%}")
    assert float(prof.time[-1]) == pytest.approx(1.0)
    assert len(errors) == 21  # t = 0, 0.05, ..., 1 s
    verdict = judge_runs("couette", "startup_40", r.out)  # <= 0.5 % at every output time
    assert verdict.passed, verdict
    assert r.summary["figures"]["max_relative_error"] == pytest.approx(errors[-1])
