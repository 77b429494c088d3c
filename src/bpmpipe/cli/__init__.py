"""The ``bpmpipe`` command line (console script ``bpmpipe = "bpmpipe.cli:main"``)."""

from bpmpipe.cli.main import main

__all__ = ["main"]
