"""``python -m vsl.cli``: the same as ``vsl``."""

from vsl.cli.main import main

raise SystemExit(main())
