"""One module per `dockassist` subcommand; each defines `register(subparsers)` and sets `func`."""
