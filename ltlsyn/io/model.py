"""Model files: planning problems as TOML data, validated into a :class:`Model`.

A model file holds data, never code: dynamics come from a catalogue
(``single_integrator``, ``affine``, ``unicycle``) or as expressions in the state
and time that :mod:`ltlsyn.expressions.parsing` parses without executing anything.  Every key is
checked: a missing, misspelled or ill-typed key is a
:class:`~ltlsyn.exceptions.ModelError` naming the file, the dotted key and the
fix.  The keys are documented in ``models/README.md``.

This module only reads and validates; :mod:`ltlsyn.io.convert` turns a
:class:`Model` into the geometric and dynamical objects of the pipeline (and
performs the checks that need geometry, such as ε against a region's radius).
"""

from __future__ import annotations

import dataclasses
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ltlsyn.exceptions import ModelError
from ltlsyn.expressions.parsing import Expr, parse_expression
from ltlsyn.io import schema as S
from ltlsyn.io.model_options import option_sections
from ltlsyn.options import (
    DYNAMICS_KINDS,
    AbstractionSpec,
    DynamicsKind,
    LimitsSpec,
    PlannerSpec,
    SimulationSpec,
    TriggerSpec,
)

__all__ = [
    "RegionSpec",
    "DynamicsSpec",
    "Model",
    "load_model",
    "model_from_dict",
]

_REGION_NAME = re.compile(r"[a-z][a-z0-9_]*")
_RESERVED = {"true", "false"}


@dataclass(frozen=True, kw_only=True)
class RegionSpec:
    """A region (or the workspace) as given: a ball, a box or an H-polytope."""

    name: str
    kind: str  # "ball" | "box" | "polytope"
    dimension: int
    center: tuple[float, ...] | None = None
    radius: float | None = None
    bounds: tuple[tuple[float, ...], ...] | None = None
    A: tuple[tuple[float, ...], ...] | None = None
    b: tuple[float, ...] | None = None
    sides: int | None = None
    key: str = ""


@dataclass(frozen=True, kw_only=True)
class DynamicsSpec:
    """Dynamics as given; only the fields of ``kind`` are set."""

    kind: DynamicsKind
    n: int
    m: int
    u_max: float | None = None
    A: tuple[tuple[float, ...], ...] | None = None
    B: tuple[tuple[float, ...], ...] | None = None
    c: tuple[float, ...] | None = None
    u_box: tuple[tuple[float, ...], ...] | None = None
    u_polytope_A: tuple[tuple[float, ...], ...] | None = None
    u_polytope_b: tuple[float, ...] | None = None
    lookahead: float | None = None
    v_max: float | None = None
    omega_max: float | None = None
    f0: tuple[Expr, ...] | None = None
    f: tuple[tuple[Expr, ...], ...] | None = None
    feedback: tuple[Expr, ...] | None = None
    text: Mapping[str, Any] = field(default_factory=dict)
    state_names: tuple[str, ...] | None = None


@dataclass(frozen=True, kw_only=True)
class Model:
    """A validated planning problem, as data (see ``models/README.md`` for the keys)."""

    name: str
    formula: str
    epsilon: float
    workspace: RegionSpec
    regions: tuple[RegionSpec, ...]
    dynamics: DynamicsSpec
    initial_state: tuple[float, ...]
    description: str = ""
    abstraction: AbstractionSpec = field(default_factory=AbstractionSpec)
    trigger: TriggerSpec = field(default_factory=TriggerSpec)
    simulation: SimulationSpec = field(default_factory=SimulationSpec)
    planner: PlannerSpec = field(default_factory=PlannerSpec)
    limits: LimitsSpec = field(default_factory=LimitsSpec)
    file: str | None = None

    @property
    def dimension(self) -> int:
        """Dimension of the workspace."""
        return self.workspace.dimension

    def region(self, name: str) -> RegionSpec:
        """The region called ``name``."""
        for r in self.regions:
            if r.name == name:
                return r
        raise KeyError(name)


def _shape(value: Any, where: S.Where, name: str, *, allow_ball: bool) -> RegionSpec:
    kinds = ["ball", "box", "polytope"] if allow_ball else ["box", "polytope"]
    data = S.table(value, where)
    present = [k for k in kinds if k in data]
    S.check_keys(data, where, optional=kinds)
    if len(present) != 1:
        raise where.error(
            f"give exactly one of {', '.join(kinds)}"
            + (f" (got {', '.join(present)})" if present else "")
        )
    kind = present[0]
    w = where / kind
    if kind == "box":
        bounds = S.matrix(data["box"], w, cols=2)
        for i, (lo, hi) in enumerate(bounds):
            if not lo < hi:
                raise (w / i).error(
                    f"box side [{lo}, {hi}] is empty; write [low, high] with low < high"
                )
        if len(bounds) < 2:
            raise w.error("a box needs at least 2 dimensions ([[lo, hi], [lo, hi]])")
        return RegionSpec(name=name, kind="box", dimension=len(bounds), bounds=bounds, key=w.key)
    if kind == "ball":
        ball = dict(S.table(data["ball"], w))
        spelled = "center"
        if "centre" in ball:  # the British spelling is an alias
            if "center" in ball:
                raise (w / "centre").error(
                    "give the ball's center once: center, or centre (an alias), not both"
                )
            ball["center"], spelled = ball.pop("centre"), "centre"
        S.check_keys(ball, w, required=["center", "radius"], optional=["sides"])
        center = S.vector(ball["center"], w / spelled)
        radius = S.number(ball["radius"], w / "radius", positive=True)
        sides = S.integer(ball["sides"], w / "sides", minimum=3) if "sides" in ball else None
        if len(center) < 2:
            raise (w / "center").error("a ball needs a centre of dimension ≥ 2")
        return RegionSpec(
            name=name,
            kind="ball",
            dimension=len(center),
            center=center,
            radius=radius,
            sides=sides,
            key=w.key,
        )
    poly = S.table(data["polytope"], w)
    S.check_keys(poly, w, required=["A", "b"])
    A = S.matrix(poly["A"], w / "A")
    b = S.vector(poly["b"], w / "b", length=len(A))
    if len(A[0]) < 2:
        raise (w / "A").error("a polytope needs dimension ≥ 2 (rows of A with ≥ 2 entries)")
    return RegionSpec(name=name, kind="polytope", dimension=len(A[0]), A=A, b=b, key=w.key)


def _exprs(value: Any, where: S.Where, n: int, length: int | None) -> tuple[Expr, ...]:
    if not isinstance(value, list):
        raise where.error(
            f'expected a list of expression strings (e.g. ["-x2", "x1"]), got {value!r}'
        )
    if length is not None and len(value) != length:
        raise where.error(
            f"expected {length} expressions (one per state component), got {len(value)}"
        )
    return tuple(parse_expression(v, n_states=n, where=str(where / i)) for i, v in enumerate(value))


def _dynamics(value: Any, where: S.Where, n_work: int) -> DynamicsSpec:
    data = dict(S.table(value, where))
    names = data.pop("state_names", None)
    spec = _dynamics_of_kind(data, where, n_work)
    if names is None:
        return spec
    return dataclasses.replace(spec, state_names=_state_names(names, where / "state_names", spec.n))


def _state_names(value: Any, where: S.Where, n: int) -> tuple[str, ...]:
    """Display names of the state's components (figures, messages): n distinct strings."""
    if not isinstance(value, list) or len(value) != n:
        raise where.error(f"expected a list of {n} names, one per state component")
    names = tuple(S.string(v, where / i).strip() for i, v in enumerate(value))
    if any(not name for name in names) or len(set(names)) != n:
        raise where.error(f"the names {list(names)} must be non-empty and distinct")
    return names


def _dynamics_of_kind(data: dict[str, Any], where: S.Where, n_work: int) -> DynamicsSpec:
    kind = (
        DynamicsKind(S.choice(data.get("kind"), where / "kind", DYNAMICS_KINDS))
        if "kind" in data
        else None
    )
    if kind is None:
        raise (where / "kind").error(f"missing; choose one of {', '.join(DYNAMICS_KINDS)}")
    if kind is DynamicsKind.SINGLE_INTEGRATOR:
        S.check_keys(data, where, required=["kind"], optional=["u_max"])
        u_max = S.number(data.get("u_max", 1.0), where / "u_max", positive=True)
        return DynamicsSpec(kind=kind, n=n_work, m=n_work, u_max=u_max)
    if kind is DynamicsKind.UNICYCLE:
        S.check_keys(data, where, required=["kind"], optional=["lookahead", "v_max", "omega_max"])
        if n_work != 2:
            raise where.error(
                f"the unicycle moves in the plane; the workspace has dimension {n_work}"
            )
        return DynamicsSpec(
            kind=kind,
            n=3,
            m=2,
            lookahead=S.number(data.get("lookahead", 0.1), where / "lookahead", positive=True),
            v_max=S.number(data.get("v_max", 1.0), where / "v_max", positive=True),
            omega_max=S.number(data.get("omega_max", 2.0), where / "omega_max", positive=True),
        )
    if kind is DynamicsKind.AFFINE:
        S.check_keys(
            data, where, required=["kind", "A", "B"], optional=["c", "u_box", "u_polytope"]
        )
        A = S.matrix(data["A"], where / "A", rows=n_work, cols=n_work)
        B = S.matrix(data["B"], where / "B", rows=n_work)
        m = len(B[0])
        c = S.vector(data["c"], where / "c", length=n_work) if "c" in data else (0.0,) * n_work
        u_box = u_pa = u_pb = None
        if "u_box" in data and "u_polytope" in data:
            raise where.error("give u_box or u_polytope, not both")
        if "u_box" in data:
            u_box = S.matrix(data["u_box"], where / "u_box", rows=m, cols=2)
            for i, (lo, hi) in enumerate(u_box):
                if not lo < hi:
                    raise (where / "u_box" / i).error(f"input range [{lo}, {hi}] is empty")
        elif "u_polytope" in data:
            w = where / "u_polytope"
            poly = S.table(data["u_polytope"], w)
            S.check_keys(poly, w, required=["A", "b"])
            u_pa = S.matrix(poly["A"], w / "A", cols=m)
            u_pb = S.vector(poly["b"], w / "b", length=len(u_pa))
        else:
            raise where.error(
                "affine dynamics need input bounds: add u_box = [[lo, hi], ...] (one per input)"
            )
        return DynamicsSpec(
            kind=kind,
            n=n_work,
            m=m,
            A=A,
            B=B,
            c=c,
            u_box=u_box,
            u_polytope_A=u_pa,
            u_polytope_b=u_pb,
        )
    S.check_keys(data, where, required=["kind", "f0", "f"], optional=["feedback"])
    f0 = _exprs(data["f0"], where / "f0", n_work, n_work)
    fw = where / "f"
    if not isinstance(data["f"], list) or not data["f"]:
        raise fw.error(
            "expected a list of input fields, one list of n expressions per input "
            '(e.g. [["-x2", "x1"]])'
        )
    f = tuple(_exprs(col, fw / i, n_work, n_work) for i, col in enumerate(data["f"]))
    feedback = None
    if "feedback" in data:
        feedback = _exprs(data["feedback"], where / "feedback", n_work, len(f))
    return DynamicsSpec(
        kind=kind,
        n=n_work,
        m=len(f),
        f0=f0,
        f=f,
        feedback=feedback,
        text={
            "f0": tuple(data["f0"]),
            "f": tuple(tuple(c) for c in data["f"]),
            "feedback": tuple(data.get("feedback", ())),
        },
    )


def model_from_dict(data: Any, *, file: str | None = None) -> Model:
    """Validate model data (as read from TOML) into a :class:`Model`.

    Parameters
    ----------
    data : mapping
        The parsed TOML document.
    file : str, optional
        Where the data came from, for error messages.

    Raises
    ------
    ModelError
        On any missing, unknown, ill-typed or inconsistent key; the message names
        the file and the dotted key.

    Examples
    --------
    >>> m = model_from_dict({
    ...     "name": "demo", "spec": {"formula": "F a", "epsilon": 0.1},
    ...     "workspace": {"box": [[0, 4], [0, 4]]},
    ...     "regions": {"a": {"box": [[3, 4], [3, 4]]}},
    ...     "dynamics": {"kind": "single_integrator"}, "initial": {"state": [1, 1]}})
    >>> m.name, m.dimension, [r.name for r in m.regions]
    ('demo', 2, ['a'])
    """
    top = S.Where(file)
    data = S.table(data, top)
    S.check_keys(
        data,
        top,
        required=["name", "spec", "workspace", "regions", "dynamics", "initial"],
        optional=["description", "abstraction", "trigger", "simulation", "planner", "limits"],
    )
    name = S.string(data["name"], top / "name")
    spec = S.table(data["spec"], top / "spec")
    S.check_keys(spec, top / "spec", required=["formula", "epsilon"])
    formula = S.string(spec["formula"], top / "spec" / "formula")
    if not formula.strip():
        raise (top / "spec" / "formula").error(
            'the formula is empty; write e.g. "F goal & G !obstacle"'
        )
    epsilon = S.number(spec["epsilon"], top / "spec" / "epsilon", positive=True)

    workspace = _shape(data["workspace"], top / "workspace", "workspace", allow_ball=False)
    n = workspace.dimension
    regions_tab = S.table(data["regions"], top / "regions")
    if not regions_tab:
        raise (top / "regions").error("no regions; add at least one [regions.<name>] table")
    regions = []
    for rname, rdata in regions_tab.items():
        w = top / "regions" / rname
        if not _REGION_NAME.fullmatch(rname) or rname in _RESERVED:
            raise w.error(
                "region names start with a lowercase letter and use only a-z, 0-9 and _ "
                "(and are not 'true' or 'false'); rename the region"
            )
        region = _shape(rdata, w, rname, allow_ball=True)
        if region.dimension != n:
            raise w.error(
                f"region has dimension {region.dimension}, the workspace {n}; they must match"
            )
        regions.append(region)

    dynamics = _dynamics(data["dynamics"], top / "dynamics", n)
    initial = S.table(data["initial"], top / "initial")
    S.check_keys(initial, top / "initial", required=["state"])
    state = S.vector(initial["state"], top / "initial" / "state")
    if len(state) != dynamics.n:
        raise (top / "initial" / "state").error(
            f"has {len(state)} components; {dynamics.kind} dynamics have state "
            f"dimension {dynamics.n}"
            + (" (x, y, θ)" if dynamics.kind is DynamicsKind.UNICYCLE else "")
        )
    description = S.string(data.get("description", ""), top / "description")
    return Model(
        name=name,
        formula=formula,
        epsilon=epsilon,
        workspace=workspace,
        regions=tuple(regions),
        dynamics=dynamics,
        initial_state=state,
        description=description,
        file=file,
        **option_sections(data, top),
    )


def load_model(path: str | Path) -> Model:
    """Read and validate a model file.

    Parameters
    ----------
    path : str or Path
        A TOML file (see ``models/README.md``).

    Raises
    ------
    ModelError
        File missing or unreadable, not TOML (with line and column), or invalid.

    Examples
    --------
    >>> import tempfile, os
    >>> text = '''name = "demo"
    ... [spec]
    ... formula = "F a"
    ... epsilon = 0.1
    ... [workspace]
    ... box = [[0, 4], [0, 4]]
    ... [regions.a]
    ... box = [[3, 4], [3, 4]]
    ... [dynamics]
    ... kind = "single_integrator"
    ... [initial]
    ... state = [1, 1]
    ... '''
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = os.path.join(d, "demo.toml")
    ...     _ = open(p, "w").write(text)
    ...     load_model(p).formula
    'F a'
    """
    p = Path(path)
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise ModelError(
            f"{p}: cannot read the model file ({exc.strerror}); check the path", file=str(p)
        ) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise ModelError(f"{p}: not UTF-8 text; model files are TOML", file=str(p)) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ModelError(f"{p}: not valid TOML: {exc}", file=str(p)) from None
    return model_from_dict(data, file=str(p))
