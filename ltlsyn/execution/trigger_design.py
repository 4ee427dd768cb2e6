"""Event triggers of Section IV, built from ε and the constants c1 … c4.

The trigger kinds (:class:`DeltaTrigger` of eq. (E:event), the
:class:`StateDifferenceTrigger` of Proposition "sufficiency", the
:class:`KappaTrigger` of the earlier work, :class:`PeriodicTrigger`) live in
:mod:`ltlsyn.execution.triggers` and are re-exported here.  This module builds them:
:func:`delta_trigger`, :func:`state_difference_trigger` and :func:`kappa_trigger`
turn ε, the constants (``ε1 = (c1 c3)/(c2 c4) ε``, or ``ε / G(T)`` for a
finite-horizon gain) and the Lipschitz constants of the dynamics and the law into a
trigger, and :class:`TriggerDesign` does so for each local law of a plan (the
threshold depends on the law).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from abstraction.dynamics.laws import Law
from abstraction.dynamics.systems import Dynamics
from ltlsyn.exceptions import SliverLawError, StabilityError, TriggerError
from ltlsyn.execution.linearization import estimate_constants
from ltlsyn.execution.lyapunov import (
    Constants,
    HorizonGain,
    LyapunovConstants,
    horizon_gain,
    lyapunov_constants,
    unit_constants,
)
from ltlsyn.execution.triggers import (
    DeltaTrigger,
    KappaTrigger,
    PeriodicTrigger,
    StateDifferenceTrigger,
    _lipschitz_tuple,
    _positive,
)
from ltlsyn.execution.tube import TubeCoordinates, coordinates_for
from ltlsyn.options import CONSTANT_CHOICES, TRIGGER_KINDS, ConstantsChoice, TriggerKind

__all__ = [
    "THRESHOLD_FLOOR",
    "TriggerDesign",
    "delta_trigger",
    "state_difference_trigger",
    "kappa_trigger",
    "kappa_bound",
]


#: Smallest usable ``ε1/ε``: a law whose trigger would need less is a sliver cell's law,
#: reported (:class:`~ltlsyn.exceptions.SliverLawError`) instead of sampling at ~1e-14.
THRESHOLD_FLOOR = 1e-6


def _constants(value: Any, where: str) -> LyapunovConstants | HorizonGain:
    if isinstance(value, LyapunovConstants | HorizonGain):
        return value
    if value == "unit":
        return unit_constants()
    raise TriggerError(
        f"{where}: constants must be LyapunovConstants, HorizonGain or 'unit' (got {value!r}); "
        "use lyapunov_constants(A) or estimate_constants(...) to compute them"
    )


def delta_trigger(eps: float, *, constants: Any) -> DeltaTrigger:
    """The δ-trigger for tube radius ``eps``: ``ε1 = constants.threshold(eps)``.

    Examples
    --------
    >>> delta_trigger(0.05, constants="unit").threshold
    0.05
    """
    c = _constants(constants, "delta_trigger")
    return DeltaTrigger(threshold=c.threshold(eps), eps=float(eps), constants=c)


def _box(lo: Any, hi: Any, where: str) -> tuple[np.ndarray, np.ndarray]:
    lo = np.asarray(lo, dtype=float).reshape(-1)
    hi = np.asarray(hi, dtype=float).reshape(-1)
    if lo.shape != hi.shape or lo.size == 0 or not np.all(np.isfinite(lo) & np.isfinite(hi)):
        raise TriggerError(
            f"{where}: lo {lo.tolist()} and hi {hi.tolist()} must be finite, same length"
        )
    if np.any(lo > hi):
        raise TriggerError(f"{where}: lo {lo.tolist()} exceeds hi {hi.tolist()} somewhere")
    return lo, hi


def state_difference_trigger(
    dyn: Dynamics,
    law: Law,
    eps: float,
    *,
    constants: Any,
    lo: Any,
    hi: Any,
    coordinates: TubeCoordinates | None = None,
) -> StateDifferenceTrigger:
    """The trigger of Proposition "sufficiency" for ``law`` on the box ``[lo, hi]``.

    ``α = Σ L_γ^i L_f^i`` with ``L_γ^i = law.lipschitz`` and ``L_f^i`` the input fields'
    Lipschitz constants over the box (in tube coordinates).

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> dyn = SimpleNamespace(lipschitz=lambda lo, hi: SimpleNamespace(f=(1.0,)))
    >>> law = SimpleNamespace(lipschitz=(1.0,))
    >>> state_difference_trigger(dyn, law, 0.05, constants="unit", lo=[-1, -1], hi=[1, 1]).alpha
    1.0
    """
    where = "state_difference_trigger"
    c = _constants(constants, where)
    lo, hi = _box(lo, hi, where)
    coords = coordinates if coordinates is not None else coordinates_for(dyn)
    l_gamma = _lipschitz_tuple(law.lipschitz, where)
    l_f = coords.input_field_lipschitz(dyn, lo, hi)
    if len(l_f) != len(l_gamma):
        raise TriggerError(
            f"{where}: the law has {len(l_gamma)} Lipschitz constants, the dynamics "
            f"{len(l_f)} inputs; they must match"
        )
    alpha = float(sum(a * b for a, b in zip(l_gamma, l_f, strict=True)))
    return StateDifferenceTrigger(
        threshold=c.threshold(eps), alpha=alpha, law_lipschitz=l_gamma, eps=float(eps), constants=c
    )


def kappa_bound(
    dyn: Dynamics,
    law: Law,
    lo: Any,
    hi: Any,
    *,
    t: float = 0.0,
    time_span: float = 0.0,
    coordinates: TubeCoordinates | None = None,
    grid: int = 9,
) -> float:
    """``κ = max_i L_γ^i · sup_Ω Σ_i ‖f_i(s, x)‖`` over the box Ω = ``[lo, hi]``.

    The supremum is taken over a ``grid``-per-axis grid that includes the box's
    vertices: exact when ``Σ‖f_i‖`` is convex on the box (affine ``f_i``), otherwise an
    estimate.  For time-varying fields (``dyn.time_invariant`` false) it is taken over
    ``grid`` times of ``[t, t + time_span]`` as well (the step's or the run's span).

    Examples
    --------
    >>> import numpy as np
    >>> from types import SimpleNamespace
    >>> dyn = SimpleNamespace(f=lambda t, x: np.array([[-x[1]], [x[0]]]))
    >>> law = SimpleNamespace(lipschitz=(1.0,))
    >>> round(kappa_bound(dyn, law, [-1, -1], [1, 1]), 6)
    1.414214
    """
    lo, hi = _box(lo, hi, "kappa_bound")
    coords = coordinates if coordinates is not None else coordinates_for(dyn)
    if grid < 2:
        raise TriggerError("kappa_bound: grid must be ≥ 2 (it includes the vertices)")
    axes = [np.linspace(a, b, grid) for a, b in zip(lo, hi, strict=True)]
    varying = not getattr(dyn, "time_invariant", True)
    if varying and not (math.isfinite(time_span) and time_span > 0.0):
        raise TriggerError(
            "kappa_bound: the input fields vary with time; give the time span the trigger "
            "must cover (time_span > 0, e.g. the horizon)"
        )
    times = np.linspace(t, t + time_span, grid) if varying else np.array([t])
    best = 0.0
    for s in times:
        for point in itertools.product(*axes):
            fields = np.asarray(coords.input_fields(dyn, float(s), np.array(point)), dtype=float)
            best = max(best, float(np.linalg.norm(fields, axis=0).sum()))
    l_gamma = _lipschitz_tuple(law.lipschitz, "kappa_bound")
    return max(l_gamma) * best


def kappa_trigger(
    dyn: Dynamics,
    law: Law,
    eps: float,
    *,
    constants: Any,
    lo: Any,
    hi: Any,
    coordinates: TubeCoordinates | None = None,
    grid: int = 9,
    t: float = 0.0,
    time_span: float = 0.0,
) -> KappaTrigger:
    """The κ-trigger for ``law`` on the box ``[lo, hi]`` (see :func:`kappa_bound`).

    Examples
    --------
    >>> import numpy as np
    >>> from types import SimpleNamespace
    >>> dyn = SimpleNamespace(f=lambda t, x: np.array([[1.0], [0.0]]))
    >>> law = SimpleNamespace(lipschitz=(2.0,))
    >>> kappa_trigger(dyn, law, 0.1, constants="unit", lo=[0, 0], hi=[1, 1]).kappa
    2.0
    """
    c = _constants(constants, "kappa_trigger")
    # κ = 0 (a constant law, or input fields that vanish): δ ≡ 0, no sample is ever
    # needed, and the trigger's radius ε1/κ is infinite
    kappa = kappa_bound(
        dyn, law, lo, hi, t=t, time_span=time_span, coordinates=coordinates, grid=grid
    )
    return KappaTrigger(threshold=c.threshold(eps), kappa=kappa, eps=float(eps), constants=c)


def _linear_in_state(
    coords: TubeCoordinates, dyn: Dynamics, law: Law, t: float, x: np.ndarray
) -> bool:
    """Whether the closed-loop matrix is the same at a few nearby states (linear error)."""
    matrix = coords.closed_loop_matrix(dyn, law, t, x)
    probes = x + 0.1 * np.eye(x.size)[: min(x.size, 3)]
    return all(
        np.allclose(coords.closed_loop_matrix(dyn, law, t, p), matrix, rtol=1e-9, atol=1e-12)
        for p in probes
    )


def _mark_estimated(c: Any, why: str) -> Any:
    if isinstance(c, HorizonGain):
        return HorizonGain(
            gain=c.gain, horizon=c.horizon, log_norm=c.log_norm, estimated=True, note=why
        )
    return LyapunovConstants(
        c1=c.c1,
        c2=c.c2,
        c3=c.c3,
        c4=c.c4,
        source=c.source,
        estimated=True,
        note=why,
        P=c.P,
        Q=c.Q,
    )


@dataclass(frozen=True, kw_only=True)
class TriggerDesign:
    """How to build a trigger for each local law of a plan.

    A plan's steps use different laws, so thresholds differ per step: the
    simulator calls :meth:`for_law` at the start of each step, with the step's
    longest allowed duration as ``horizon``.

    Parameters
    ----------
    kind : TriggerKind or its name
        Which trigger: ``"delta"``, ``"state_difference"``, ``"kappa"``, ``"periodic"``.
    eps : float, optional
        Tube radius ε (all kinds but periodic).
    constants : ConstantsChoice or its name, or given constants
        ``"lyapunov"``: :func:`~ltlsyn.execution.lyapunov_constants` of the closed-loop
        matrix in tube coordinates at the step's start state (needs it Hurwitz);
        ``"horizon"``: :func:`~ltlsyn.execution.horizon_gain` of that matrix over the
        step's horizon (no stability needed: exit laws of constant velocity have
        ``K = 0``); ``"auto"``: whichever of the two gives the larger ε1.  These are
        exact for linear error dynamics; when the matrix differs at nearby points they
        are marked estimated.  ``"estimated"``:
        :func:`~ltlsyn.execution.estimate_constants` along the reference over
        ``estimate_horizon``; ``"unit"``: the paper's choice.  A
        :class:`~ltlsyn.execution.LyapunovConstants` or
        :class:`~ltlsyn.execution.HorizonGain` is used as given.
    period : float, optional
        The period (periodic only).
    lo, hi : array_like, optional
        The domain box for the Lipschitz constants (state_difference, kappa).
    estimate_horizon : float
        Horizon of the reference stretch used by ``constants="estimated"``.

    Examples
    --------
    >>> TriggerDesign(kind="periodic", period=0.1).for_law(None, None, 0.0, None).period
    0.1
    """

    kind: TriggerKind
    eps: float | None = None
    constants: ConstantsChoice | Constants = ConstantsChoice.LYAPUNOV
    period: float | None = None
    lo: Any = None
    hi: Any = None
    estimate_horizon: float = 10.0

    def __post_init__(self) -> None:
        where = "TriggerDesign"
        if self.kind not in TRIGGER_KINDS:
            raise TriggerError(f"{where}: kind {self.kind!r} is not one of {TRIGGER_KINDS}")
        object.__setattr__(self, "kind", TriggerKind(self.kind))
        if self.kind is TriggerKind.PERIODIC:
            if self.period is None:
                raise TriggerError(f"{where}: kind 'periodic' needs period > 0")
            _positive(self.period, "period", where)
            return
        if self.eps is None:
            raise TriggerError(f"{where}: kind {self.kind!r} needs eps > 0")
        _positive(self.eps, "eps", where)
        if not isinstance(self.constants, LyapunovConstants | HorizonGain):
            if self.constants not in CONSTANT_CHOICES:
                raise TriggerError(
                    f"{where}: constants {self.constants!r} must be LyapunovConstants, "
                    f"HorizonGain or one of {CONSTANT_CHOICES}"
                )
            object.__setattr__(self, "constants", ConstantsChoice(self.constants))
        if self.kind in (TriggerKind.STATE_DIFFERENCE, TriggerKind.KAPPA) and (
            self.lo is None or self.hi is None
        ):
            raise TriggerError(
                f"{where}: kind {self.kind!r} needs the domain box lo, hi for the Lipschitz "
                "constants (e.g. the workspace)"
            )

    def constants_for(
        self,
        dyn: Dynamics,
        law: Law,
        t: float,
        x: np.ndarray,
        *,
        coordinates: TubeCoordinates | None = None,
        horizon: float | None = None,
    ) -> LyapunovConstants | HorizonGain:
        """The constants this design uses for ``law`` from state ``x`` at time ``t``.

        ``horizon`` is the longest time the law can act (needed by ``"horizon"``; used
        by ``"auto"`` when given).
        """
        coords = coordinates if coordinates is not None else coordinates_for(dyn)
        if isinstance(self.constants, LyapunovConstants | HorizonGain):
            return self.constants
        if self.constants is ConstantsChoice.UNIT:
            return unit_constants()
        x = np.asarray(x, dtype=float)
        if self.constants is ConstantsChoice.ESTIMATED:
            return estimate_constants(
                dyn,
                law,
                x,
                t=t,
                horizon=self.estimate_horizon,
                jacobian=lambda s, y: coords.closed_loop_matrix(dyn, law, s, y),
            )
        matrix = coords.closed_loop_matrix(dyn, law, t, x)
        choice = self.constants
        if choice is ConstantsChoice.HORIZON and (horizon is None or not math.isfinite(horizon)):
            raise TriggerError(
                "TriggerDesign: constants 'horizon' needs a finite horizon (the step's time "
                "bound); use 'lyapunov' for a law that acts forever"
            )
        options: list[LyapunovConstants | HorizonGain] = []
        finite = horizon is not None and math.isfinite(horizon)
        sliver: SliverLawError | None = None
        if choice in (ConstantsChoice.HORIZON, ConstantsChoice.AUTO) and finite:
            try:
                options.append(horizon_gain(matrix, float(horizon)))  # type: ignore[arg-type]
            except SliverLawError as exc:
                if choice is ConstantsChoice.HORIZON:
                    raise
                sliver = exc
        if choice is ConstantsChoice.LYAPUNOV or (choice is ConstantsChoice.AUTO and not options):
            try:
                options.append(lyapunov_constants(matrix))
            except StabilityError as exc:
                if sliver is not None:
                    raise sliver from None
                raise StabilityError(
                    f"{exc}. A plan's exit laws often have K = 0; constants='horizon' or "
                    "'auto' use the finite-horizon gain over the step's time limit instead"
                ) from None
        elif choice is ConstantsChoice.AUTO:
            try:
                options.append(lyapunov_constants(matrix))
            except StabilityError:
                if sliver is not None:
                    raise sliver from None
        if not options and sliver is not None:
            raise sliver
        best = max(options, key=lambda c: c.ratio)
        if best.ratio < THRESHOLD_FLOOR:
            raise SliverLawError(
                f"TriggerDesign: the law's trigger would need ε1 = {best.ratio:.3g}·ε "
                f"({best.note}), below the floor {THRESHOLD_FLOOR:g}·ε: this is the law of a "
                "sliver cell — refine the partition (abstraction.max_cell_size) or use route "
                'laws ([planner] laws = "route")'
            )
        if _linear_in_state(coords, dyn, law, t, x):
            return best
        return _mark_estimated(
            best,
            f"{best.note}; the closed loop is not linear (matrix taken at the step's start "
            "state), so this is an estimate",
        )

    def for_law(
        self,
        dyn: Dynamics,
        law: Law,
        t: float,
        x: Any,
        *,
        coordinates: TubeCoordinates | None = None,
        horizon: float | None = None,
    ) -> DeltaTrigger | StateDifferenceTrigger | KappaTrigger | PeriodicTrigger:
        """The trigger for ``law``, designed at the step's start ``(t, x)``."""
        if self.kind is TriggerKind.PERIODIC:
            assert self.period is not None  # checked at construction
            return PeriodicTrigger(period=float(self.period), eps=self.eps)
        if self.kind in (TriggerKind.DYNAMIC_DELTA, TriggerKind.ORACLE):
            raise TriggerError(
                f"TriggerDesign: {self.kind.value!r} runs on route segments "
                "(ltlsyn.execution.simulate_route); for one law use 'delta', "
                "'state_difference', 'kappa' or 'periodic'"
            )
        assert self.eps is not None  # checked at construction
        coords = coordinates if coordinates is not None else coordinates_for(dyn)
        c = self.constants_for(dyn, law, t, x, coordinates=coords, horizon=horizon)
        if self.kind is TriggerKind.DELTA:
            return delta_trigger(self.eps, constants=c)
        if self.kind is TriggerKind.STATE_DIFFERENCE:
            return state_difference_trigger(
                dyn, law, self.eps, constants=c, lo=self.lo, hi=self.hi, coordinates=coords
            )
        span = float(horizon) if horizon is not None and math.isfinite(horizon) else 0.0
        return kappa_trigger(
            dyn,
            law,
            self.eps,
            constants=c,
            lo=self.lo,
            hi=self.hi,
            coordinates=coords,
            t=float(t),
            time_span=span,
        )
