"""``python -m geeros.i18n [--check]``: the cockpit's labels (see :mod:`geeros.i18n.web`)."""

from geeros.i18n.web import main

raise SystemExit(main())
