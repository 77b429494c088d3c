"""``python -m bpmpipe.campaign <subcommand>``: the campaign subcommands on their own.

The Snakemake rules run the campaign subcommands this way, so the workflow depends only
on :mod:`bpmpipe.campaign`; the same subcommands are part of ``bpmpipe`` itself through
:func:`bpmpipe.campaign.commands.register`.  Exit codes: 0 success, 2 bad input (one line
naming the parameter and what is allowed), 130 interrupted; ``simulate`` passes on the
exit code of an unfinished test.
"""

import argparse
import sys

from bpmpipe.campaign.commands import register
from bpmpipe.errors import FileInputError, InputError


def main(argv=None):
    """Parse ``argv`` and run one campaign subcommand; return its exit code."""
    parser = argparse.ArgumentParser(
        prog="python -m bpmpipe.campaign",
        description="The steps of a bpmpipe calibration campaign (run by the Snakefile) and "
                    "its progress commands.  Units are SI (angles in degrees).")
    register(parser.add_subparsers(dest="command", required=True))
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["run"] and argv[1:2] not in (["--"], ["-h"], ["--help"]):
        argv = ["run", "--", *argv[1:]]  # everything after `run` is Snakemake's
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (InputError, FileInputError) as error:
        print(f"bpmpipe {args.command}: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"bpmpipe {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
