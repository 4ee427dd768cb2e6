"""The ``ltlsyn`` command line: ``solve``, ``check`` and ``automaton``.

:func:`main` is the entry point of the ``ltlsyn`` script and of
``python -m ltlsyn``; the commands and their exit statuses are documented in the
README.

Examples
--------
>>> from ltlsyn.cli import main
>>> main(["automaton", "F a & G !b", "--regions", "a,b"])  # doctest: +ELLIPSIS
formula    Fa & G!b
...
0
"""

from ltlsyn.cli.main import build_parser, main

__all__ = ["main", "build_parser"]
