"""bpmpipe: calibration of bonded-particle models of rock.

The Python API (see ``docs/api.md``): :func:`bpmpipe.params.resolve` for the
parameters, :func:`bpmpipe.specimen.genesis.make_specimen` for a specimen,
:func:`bpmpipe.lab.ucs.run_ucs`, :func:`bpmpipe.lab.bts.run_bts` and
:func:`bpmpipe.lab.triaxial.run_triaxial` for the virtual tests,
:func:`bpmpipe.data.runfile.read_run` for a run file and
:func:`bpmpipe.campaign.collect.read_dataset` for a campaign's dataset.
"""

#: the one place of the package version (pyproject.toml reads it from here)
__version__ = "0.1.0"
