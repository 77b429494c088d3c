"""The ``bpmpipe`` command line (console script ``bpmpipe = "bpmpipe.cli:main"``).

:mod:`~bpmpipe.cli.main` builds the parser and runs a command; the commands live in
:mod:`~bpmpipe.cli.lab` (virtual tests), :mod:`~bpmpipe.cli.labdata` (laboratory data
sets), :mod:`~bpmpipe.cli.performance` (bench, warmup) and
:mod:`bpmpipe.cli.campaign` (campaign stages); :mod:`~bpmpipe.cli.options` holds
the options they share and :mod:`~bpmpipe.cli.ranks` the MPI rank of the process.
"""

from bpmpipe.cli.main import main

__all__ = ["main"]
