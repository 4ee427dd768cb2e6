"""``python -m ltlsyn``: the same command line as the ``ltlsyn`` script."""

from ltlsyn.cli.main import main

raise SystemExit(main())
