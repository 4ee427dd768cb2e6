"""Model-expression enclosures: sampled values inside, the closed loop's Jacobian too."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import ltlsyn
from ltlsyn.expressions.evaluation import compile_vector
from ltlsyn.expressions.parsing import parse_expression
from ltlsyn.io.enclosure import ExpressionEnclosure, enclose

TEXTS = [
    "x1*sin(x2) - x2^2",
    "exp(-x1)*cos(3*x2) + t",
    "tanh(x1 - x2)/(2 + x1^2)",
    "sqrt(1 + x1^2) * atan(x2)",
    "abs(x1) - max(x1, x2) + min(x2, 0.5)",
]

coord = st.floats(-3, 3, allow_nan=False)


@settings(max_examples=150, deadline=None)
@given(st.sampled_from(TEXTS), coord, coord, coord, coord, st.floats(0, 2))
def test_values_at_sampled_points_lie_in_the_enclosure(text, a, b, c, d, t):
    expr = parse_expression(text, n_states=2)
    lo = np.array([min(a, b), min(c, d)])
    hi = np.array([max(a, b), max(c, d)])
    env = {"x1": ltlsyn_interval(lo[0], hi[0]), "x2": ltlsyn_interval(lo[1], hi[1])}
    env["t"] = ltlsyn_interval(t, t)
    box = enclose(expr, env)
    rng = np.random.default_rng(0)
    points = lo + (hi - lo) * rng.random((200, 2))
    values = compile_vector([expr], n_states=2)(t, points)[:, 0]
    values = values[np.isfinite(values)]
    assert np.all(values >= box.lo) and np.all(values <= box.hi)


def ltlsyn_interval(lo, hi):
    from abstraction.dynamics.intervals import Interval

    return Interval(float(lo), float(hi))


def test_the_closed_loop_jacobian_encloses_finite_differences():
    problem = ltlsyn.load_problem("models/paper_example1.toml")
    enc = problem.enclosure
    assert isinstance(enc, ExpressionEnclosure)
    lo, hi = np.array([-0.3, 0.2]), np.array([0.4, 0.9])
    J_lo, J_hi = enc.closed_loop_jacobian((0.0, 0.0), lo, hi)

    def F(x):
        return problem.dyn.rhs(0.0, x, problem.feedback(x))

    rng = np.random.default_rng(1)
    for x in lo + (hi - lo) * rng.random((50, 2)):
        h = 1e-6
        J = np.column_stack([(F(x + h * e) - F(x - h * e)) / (2 * h) for e in np.eye(2)])
        assert np.all(J >= J_lo - 1e-6) and np.all(J <= J_hi + 1e-6)
