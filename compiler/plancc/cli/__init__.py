"""The `plancc` command line (docs/cli.md): one module per command, each only parsing and printing."""

from plancc.cli.main import main

__all__ = ["main"]
