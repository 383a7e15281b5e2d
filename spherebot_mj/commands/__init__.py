"""One module per command: each has ``add(subparsers)`` and the functions it runs."""
