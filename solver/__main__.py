"""``python -m solver`` is the ``fluidbed`` command line."""

from .cli import main

raise SystemExit(main())
