"""``python -m geeros``: the command line."""

from geeros.cli import main

raise SystemExit(main())
