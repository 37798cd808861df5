"""The optimiser on routes of our own, not the thesis's (small versions of the example
models in models/): an overland conveyor over a hill with three pulley drives, a
downhill (regenerative) conveyor with a braking drive, and a long carry side with a
booster (tripper) drive. Each converges with the default solver settings, verifies on
every loading case, and is no worse than the best strategy it started from."""

from pathlib import Path

import pytest

from seqopt.limits import check_limits
from seqopt.optimise.objective import objective_of_runs
from seqopt.optimise.solve import best_strategy, optimise
from seqopt.optimise.transcription import breakpoint_rows
from seqopt.schema.problem import load_problem
from seqopt.simulate import compile_model

DATA = Path(__file__).parent / "data"
ROUTES = ["small_overland_hill", "small_downhill_regenerative", "small_booster_tripper"]
FULL_SIZE = ["example_overland_hill_3drive", "example_downhill_regenerative",
             "example_booster_tripper"]


def _converges_verifies_and_improves(problem):
    assert len(problem.problem.loading) == 2
    res = optimise(problem)
    v = res.verification
    assert v["passed"], v["mismatches"]
    assert {r.mesh.loading for r in res.results} == set(problem.problem.loading)
    for r in res.results:
        assert not check_limits(problem, r, tolerance=problem.problem.solver.limit_tolerance)
    compiled = {case: compile_model(problem.model, case, v["elements"])
                for case in problem.problem.loading}
    _name, _sched, runs, _all = best_strategy(problem, compiled,
                                              problem.problem.decision.settle_s, lambda m: None)
    warm = objective_of_runs(problem, runs, breakpoint_rows(_sched))
    found = objective_of_runs(problem, res.results, breakpoint_rows(res.schedule))
    assert found <= warm * (1 + problem.problem.solver.peak_agreement)


@pytest.mark.parametrize("route", ROUTES)
def test_route_converges_verifies_and_improves(route):
    _converges_verifies_and_improves(load_problem(DATA / f"{route}_problem.toml"))


@pytest.mark.slow
@pytest.mark.parametrize("route", FULL_SIZE)
def test_full_size_route_converges_verifies_and_improves(route):
    """The full-size example problems on their own meshes (about 2 min each)."""
    _converges_verifies_and_improves(load_problem(route))


@pytest.mark.parametrize("route", FULL_SIZE)
def test_full_size_example_problems_load(route):
    problem = load_problem(route)
    assert problem.model.meta.name and len(problem.model.drives) >= 2
