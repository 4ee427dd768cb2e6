"""Delays with a given feedback: the trigger absorbs them, or the model is refused (issue 14)."""

from __future__ import annotations

import dataclasses
import re

import pytest

import ltlsyn
from ltlsyn.exceptions import ModelError
from ltlsyn.execution.delays import DelayTolerantTrigger
from ltlsyn.run_setup import delay_tolerant, trigger_design
from tests.paths import REPO


def example1(tmp_path, trigger: str, delay: float):
    text = (REPO / "models" / "paper_example1.toml").read_text()
    text = re.sub(r'(?m)^kind = "delta"$', f'kind = "{trigger}"', text)
    text = text.replace(
        "[simulation]", f'[simulation]\ndelay = {{ kind = "constant", value = {delay} }}'
    )
    path = tmp_path / "example1.toml"
    path.write_text(text)
    return ltlsyn.load_problem(path)


def test_the_delta_trigger_with_delays_is_refused_naming_the_analysis(tmp_path):
    problem = example1(tmp_path, "delta", 0.001)
    with pytest.raises(ModelError, match=r"simulation\.delay.*Implication of Delays"):
        ltlsyn.execute(problem)


def test_a_small_delay_is_absorbed_by_the_kappa_trigger_and_the_tube_holds(tmp_path):
    problem = example1(tmp_path, "kappa", 0.001)
    design = trigger_design(problem)
    base = design.for_law(problem.dyn, problem.feedback, 0.0, problem.x0, horizon=15.0)
    trig = delay_tolerant(problem, base)
    assert isinstance(trig, DelayTolerantTrigger) and trig.max_delay == 0.001
    run = ltlsyn.execute(problem)
    assert run.arrival_times[1:] == pytest.approx(run.sample_times[1:] + 0.001)
    assert run.tube_error <= problem.eps


def test_a_delay_beyond_the_bound_is_refused_with_the_bound(tmp_path):
    problem = example1(tmp_path, "state_difference", 0.5)
    with pytest.raises(ModelError, match=r"exceeds what the trigger can absorb.*\(E:bd\)"):
        ltlsyn.execute(problem)


def test_without_delays_the_trigger_is_left_as_designed(tmp_path):
    problem = ltlsyn.load_problem(REPO / "models" / "paper_example1.toml")
    assert problem.simulation.delay.kind in (None, "none")
    sim = dataclasses.replace(problem.simulation)
    assert ltlsyn.execute(dataclasses.replace(problem, simulation=sim)).n_events == 9
