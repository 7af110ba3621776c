"""One module per `dockassist experiment NAME`; each defines `register(subparsers)` setting `func`."""
