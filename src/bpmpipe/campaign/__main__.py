"""``python -m bpmpipe.campaign <subcommand>``: the campaign subcommands on their own
(:func:`bpmpipe.cli.campaign.main`), as the Snakemake rules run them."""

import sys

from bpmpipe.cli.campaign import main

if __name__ == "__main__":
    sys.exit(main())
