"""The checks of a decomposition name the quantity (decomposition, ranks), never a
command-line option: the command line presents its own ``--decomposition``."""

import pytest

from bpmpipe.errors import InputError
from bpmpipe.parallel.decomposition import choose_dims, validate_dims

EXTENT = (0.05, 0.05, 0.1)
CUTOFF = 0.004


@pytest.mark.parametrize("dims", [(1, 1, 3), (0, 1, 2), (1, 2)])
def test_a_decomposition_not_matching_the_rank_count_is_refused(dims):
    with pytest.raises(InputError) as caught:
        validate_dims(dims, 2, EXTENT, CUTOFF)
    assert caught.value.parameter == "decomposition"
    assert "number of ranks (2)" in str(caught.value) and "--" not in str(caught.value)


def test_more_sub_domains_than_fit_across_the_specimen_are_refused():
    with pytest.raises(InputError) as caught:
        validate_dims((20, 1, 1), 20, EXTENT, CUTOFF)
    assert caught.value.parameter == "ranks"
    assert "at most 12 sub-domains fit across it" in str(caught.value)
    assert "--" not in str(caught.value)


def test_a_tall_specimen_is_cut_into_slabs_along_z():
    assert validate_dims(choose_dims(4, EXTENT), 4, EXTENT, CUTOFF) == (1, 1, 4)
