"""Run ``bpmpipe`` in-process (the virtual-lab subcommands among the others)."""

from bpmpipe.cli import main


def run_cli(monkeypatch, argv):
    """``bpmpipe.cli.main(argv)`` with every argument made a string.

    ``monkeypatch`` is kept for the callers: the lab subcommands used to be patched
    into the parser; now :func:`bpmpipe.cli.main.build_parser` has them.
    """
    return main([str(a) for a in argv])
