"""The cavity's two references (solver/cases/cavity/ghia.py): Ghia, Ghia & Shin (1982)'s tables with
their misprints left out of the errors, and the converged solution at Ghia's points, against which
Ghia's own errors are what the literature says of them."""
import numpy as np
import pytest

from solver.cases.cavity import ghia as cavity_ghia


def test_the_misprinted_re400_point_is_left_out_of_ghias_errors():
    yg, ug, xg, vg = cavity_ghia.ghia_points(400)
    at = np.isclose(xg, 0.9063)
    assert at.sum() == 1 and vg[at][0] == pytest.approx(-0.23827)  # kept as printed
    off = vg.copy()
    off[at] += 0.5
    assert cavity_ghia.ghia_errors(ug, off, 400) == (0.0, 0.0)
    off[np.isclose(xg, 0.9453)] += 0.01  # any other point counts
    assert cavity_ghia.ghia_errors(ug, off, 400)[1] == pytest.approx(0.01)


def test_the_converged_solution_is_smooth_where_ghia_misprinted():
    """Re = 400, v on y = l/2 at x = 0.9453, 0.9063, 0.8594: the converged values fall
    monotonically (the printed -0.23827 breaks that), and Ghia's other points are within 0.0062."""
    (xr, vs) = cavity_ghia.reference_tables()["v"]
    v = dict(zip(np.round(xr, 4), vs[400]))
    assert v[0.9453] > v[0.9063] > v[0.8594]
    _, ug, xg, vg = cavity_ghia.ghia_points(400)
    ok = ~np.isclose(xg, 0.9063)
    _, err_v = cavity_ghia.reference_errors(ug, vg, 400)
    assert err_v > 0.15  # the misprint itself, against the converged value
    ref_v = np.interp(xg, xr[::-1], vs[400][::-1])
    assert np.abs(vg - ref_v)[ok].max() < 0.0065


@pytest.mark.parametrize("re,largest", [(100, (0.0049, 0.0093)), (1000, (0.0064, 0.0184))])
def test_ghias_own_distance_from_the_converged_solution(re, largest):
    """Ghia's 129^2 solution differs from the converged one near the walls by up to these amounts
    (u, v); at Re = 1000 that is Ghia - Botella & Peyret (1998) as the literature quotes it."""
    _, ug, _, vg = cavity_ghia.ghia_points(re)
    assert cavity_ghia.reference_errors(ug, vg, re) == pytest.approx(largest, abs=1e-4)


def test_the_reference_is_at_ghias_points_and_zero_on_the_walls():
    tables, ghia = cavity_ghia.reference_tables(), cavity_ghia.ghia_tables()
    for key in ("u", "v"):
        np.testing.assert_array_equal(tables[key][0], ghia[key][0])
        for re, values in tables[key][1].items():
            ends = values[[0, -1]]
            assert set(np.round(ends, 12)) <= {0.0, 1.0} and np.all(np.abs(values) <= 1.0)
    assert sorted(tables["u"][1]) == [100, 400, 1000] and cavity_ghia.has_reference(400)
    assert not cavity_ghia.has_reference(3200)
