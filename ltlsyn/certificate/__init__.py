"""The independent certificate check of an exported controller (``ltlsyn certify``).

:func:`certify` re-checks ``controller.json`` from the file alone — no partition,
planner, LP solver or Spot — in exact rational arithmetic: the Habets–van Schuppen
vertex conditions of every cell a route law certifies, the input bounds, the
exit-time bounds, the robust labels of the used cells, the lasso as an accepting
run of the robust formula's automaton, the log-norm bounds the trigger uses, and
the trigger's settings (docs/controller.md §3).  The result is a
:class:`CertificateReport`; a failure names the item (cell, vertex, condition, by
how much).

Examples
--------
>>> from ltlsyn.certificate import certify
>>> certify({"format": "ltlsyn-controller", "version": 9})
Traceback (most recent call last):
...
ltlsyn.exceptions.BundleError: controller.json: schema version 9; this ltlsyn reads version 1
"""

from ltlsyn.certificate.checks import CertificateReport, CheckKind, Finding, certify
from ltlsyn.certificate.hoa import HoaAutomaton, read_hoa

__all__ = ["certify", "CertificateReport", "CheckKind", "Finding", "read_hoa", "HoaAutomaton"]
