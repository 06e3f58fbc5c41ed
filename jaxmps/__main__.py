"""``python -m jaxmps``: the command line."""

from jaxmps.cli import main

raise SystemExit(main())
