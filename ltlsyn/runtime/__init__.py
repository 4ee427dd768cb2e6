"""The exported controller's runtime: numpy only, no Spot, no scipy, no matplotlib.

``ltlsyn solve`` writes ``controller.json`` (docs/controller.md).  This package is
what runs it outside the solver:

* :func:`load_controller` reads it into a :class:`Controller`;
  ``ctrl.reset(x0)`` starts the plan, ``u, sampled = ctrl.step(t, x)`` is one tick
  of the paper's loop (the event generator decides whether the measured ``x`` is
  sent; ``u`` is the input the controller holds); ``ctrl.segment``,
  ``ctrl.plan_step`` and ``ctrl.automaton_state`` say where in the plan it is;
* :func:`closed_loop` drives it with a plain fixed-step integrator;
* :func:`load_bundle` gives the file's validated data (:class:`ControllerBundle`).

Examples
--------
>>> import sys, subprocess
>>> heavy = "{'spot', 'scipy', 'matplotlib', 'abstraction.geometry'}"
>>> code = f"import ltlsyn.runtime, sys; print(sorted({heavy} & set(sys.modules)))"
>>> subprocess.run([sys.executable, "-c", code], capture_output=True, text=True).stdout.strip()
'[]'
"""

from ltlsyn.runtime.bundle import ControllerBundle, load_bundle, read_bundle
from ltlsyn.runtime.controller import Controller, Sample, load_controller
from ltlsyn.runtime.loop import ClosedLoopRun, closed_loop, rk4_step

__all__ = [
    "load_controller",
    "Controller",
    "Sample",
    "closed_loop",
    "ClosedLoopRun",
    "rk4_step",
    "load_bundle",
    "read_bundle",
    "ControllerBundle",
]
