"""Subcommands of the `trum` command line: each module has ``add_arguments`` and ``run``."""
