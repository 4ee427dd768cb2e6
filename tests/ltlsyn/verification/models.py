"""Model data for the verdict tests: the limit cycle of issue 14 and random given feedbacks."""

from __future__ import annotations

import copy
from typing import Any

from hypothesis import strategies as st

import ltlsyn
from ltlsyn.io import problem_from_model
from ltlsyn.io.model import model_from_dict

#: The trajectory circles the unit circle through region ``a`` forever.
LIMIT_CYCLE: dict[str, Any] = {
    "name": "limit-cycle",
    "spec": {"formula": "F G !a", "epsilon": 0.05},
    "workspace": {"box": [[-2, 2], [-2, 2]]},
    "regions": {"a": {"box": [[-0.3, 0.3], [0.7, 1.3]]}},
    "dynamics": {
        "kind": "input_affine",
        "f0": ["x1*(1 - x1^2 - x2^2) - x2", "x2*(1 - x1^2 - x2^2) + x1"],
        "f": [["1", "0"]],
        "feedback": ["-0.1*x1"],
    },
    "initial": {"state": [1, 0]},
    "trigger": {"kind": "delta", "constants": {"c1": 1.0, "c2": 1.0, "c3": 0.02, "c4": 1.0}},
    "simulation": {"horizon": 18.0},
}


def with_changes(data: dict[str, Any], **changes: Any) -> dict[str, Any]:
    """A deep copy of model data with ``table=value`` (dotted keys ``spec.formula``) replaced."""
    out = copy.deepcopy(data)
    for key, value in changes.items():
        *path, last = key.split("__")
        node = out
        for part in path:
            node = node.setdefault(part, {})
        node[last] = value
    return out


def problem_of(data: dict[str, Any]) -> ltlsyn.Problem:
    return problem_from_model(model_from_dict(data))


FORMULAS = ["F G a", "F G !a", "G !a", "F a", "G F a", "!a U a", "F a & F G !a", "G (a -> F !a)"]

coefficient = st.floats(-1.0, 1.0, allow_nan=False).map(lambda v: round(v, 3))
rate = st.floats(0.3, 1.5, allow_nan=False).map(lambda v: round(v, 3))


@st.composite
def given_feedback_models(draw: st.DrawFn) -> dict[str, Any]:
    """A random 2-D input-affine system, mostly stable near an equilibrium, with a feedback.

    Drift: a damped rotation plus a quadratic term and an offset (so the equilibrium
    moves); one input field (constant or state-dependent); a linear feedback.  The
    region ``a`` is a random box; the formula one of :data:`FORMULAS`.
    """
    decay, spin = draw(rate), draw(coefficient)
    q = [round(draw(coefficient) * 0.3, 3) for _ in range(2)]
    c = [round(draw(coefficient) * 0.5, 3) for _ in range(2)]
    b = [draw(coefficient) for _ in range(2)]
    k = [round(draw(coefficient) * 0.5, 3) for _ in range(2)]
    f0 = [
        f"-({decay})*x1 + ({spin})*x2 + ({q[0]})*x2^2 + ({c[0]})",
        f"-({spin})*x1 - ({decay})*x2 + ({q[1]})*x1*x2 + ({c[1]})",
    ]
    field = [str(b[0]), str(b[1])] if draw(st.booleans()) else [str(b[0]), f"({b[1]})*x1"]
    cx, cy = round(draw(st.floats(-1.2, 1.2)), 3), round(draw(st.floats(-1.2, 1.2)), 3)
    half = round(draw(st.floats(0.15, 0.8)), 3)
    x0 = [round(draw(st.floats(-1.8, 1.8)), 3), round(draw(st.floats(-1.8, 1.8)), 3)]
    return {
        "name": "random-given-feedback",
        "spec": {"formula": draw(st.sampled_from(FORMULAS)), "epsilon": 0.05},
        "workspace": {"box": [[-3, 3], [-3, 3]]},
        "regions": {"a": {"box": [[cx - half, cx + half], [cy - half, cy + half]]}},
        "dynamics": {
            "kind": "input_affine",
            "f0": f0,
            "f": [field],
            "feedback": [f"({k[0]})*x1 + ({k[1]})*x2"],
        },
        "initial": {"state": x0},
        "trigger": {"kind": "delta", "constants": "unit"},
        "simulation": {"horizon": 6.0, "zeno_floor": 1e-3},
    }
