"""Everything that crosses the process boundary: model files, outputs, exports, figures.

* model files — :func:`load_model` reads and validates TOML into a :class:`Model`
  (schema in ``models/README.md``; expressions by ltlsyn's own parser, never
  ``eval``); :func:`problem_from_model` turns it into a
  :class:`~ltlsyn.problem.Problem`;
* outputs — :class:`OutputDir` (atomic writes, a manifest),
  :func:`build_report` (``report.json``), :func:`write_outputs` (every file of
  ``ltlsyn solve``);
* exports — :func:`product_to_dot`, :func:`fts_plan_to_dot`, :func:`fts_to_hoa`;
* figures — drawn by :mod:`ltlsyn.figures` (matplotlib is imported only there,
  and only when a figure is drawn), written here through :class:`OutputDir`.

Examples
--------
>>> from ltlsyn.io import load_model, problem_from_model
>>> problem = problem_from_model(load_model("models/paper_example1.toml"))
>>> problem.name, problem.robust.text
('paper-example-1', 'FGr1_in')
"""

from ltlsyn.io.convert import dynamics_from_spec, problem_from_model, region_from_spec
from ltlsyn.io.export import fts_plan_to_dot, fts_to_hoa, product_to_dot
from ltlsyn.io.model import DynamicsSpec, Model, RegionSpec, load_model, model_from_dict
from ltlsyn.io.output import OutputDir
from ltlsyn.io.report import build_report, trajectory_csv, write_outputs

__all__ = [
    "Model",
    "RegionSpec",
    "DynamicsSpec",
    "load_model",
    "model_from_dict",
    "problem_from_model",
    "region_from_spec",
    "dynamics_from_spec",
    "OutputDir",
    "build_report",
    "trajectory_csv",
    "write_outputs",
    "product_to_dot",
    "fts_plan_to_dot",
    "fts_to_hoa",
]
