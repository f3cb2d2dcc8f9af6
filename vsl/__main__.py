"""``python -m vsl``: the same as the ``vsl`` command."""

from vsl.cli.main import main

raise SystemExit(main())
