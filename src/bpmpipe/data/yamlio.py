"""Reading YAML config and lab files, with numbers written the way scientists write them.

PyYAML resolves plain scalars by the YAML 1.1 rules, under which ``2e8``, ``1E-7`` and
``.5e3`` are *strings* (a 1.1 float needs a dot and a signed exponent: ``2.0e+8``).
:class:`YamlLoader` is a :class:`yaml.SafeLoader` whose float resolver also accepts
those forms (as YAML 1.2 does); everything else (ints, booleans, ``null``, ``.inf``,
sexagesimal ``1:30``) is resolved as before.  Every YAML file bpmpipe reads goes through
:func:`load_yaml`.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import IO, Any

import yaml

from bpmpipe.errors import FileInputError

FLOAT_TAG = "tag:yaml.org,2002:float"

#: YAML 1.1 floats plus exponents without a dot or an exponent sign (2e8, 1E-7, .5e3)
FLOAT_PATTERN = re.compile(
    r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)[eE][-+]?[0-9]+
        |[-+]?\.[0-9][0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?[0-9][0-9_]*(?::[0-5]?[0-9])+\.[0-9_]*
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
    re.VERBOSE,
)


class YamlLoader(yaml.SafeLoader):
    """:class:`yaml.SafeLoader` that reads ``2e8``, ``1E-7`` and ``.5e3`` as floats."""


# a copy of SafeLoader's resolvers without its float rule, then the wider rule
YamlLoader.yaml_implicit_resolvers = {
    first: [(tag, regexp) for tag, regexp in resolvers if tag != FLOAT_TAG]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
YamlLoader.add_implicit_resolver(FLOAT_TAG, FLOAT_PATTERN, list("-+0123456789."))


def load_yaml(source: str | os.PathLike | IO[str], role: str | None = None) -> Any:
    """Parse YAML with :class:`YamlLoader`.

    Parameters
    ----------
    source : str, path or text stream
        A :class:`pathlib.Path` (any :class:`os.PathLike`) is read as a file; a ``str``
        is the YAML text itself; an open stream is read to its end.
    role : str, optional
        What the file is to the caller ("config file", "lab data file", ...).  Given a
        path and a role, a missing or unreadable file and a YAML syntax error raise
        :class:`~bpmpipe.errors.FileInputError` naming the role and the path; without a
        role the :class:`OSError` / :class:`yaml.YAMLError` propagates.

    Returns
    -------
    The parsed document (``None`` for an empty one).

    Examples
    --------
    >>> load_yaml("bond: {tensile_strength: 2e8, cohesion: 1.5E+8}")
    {'bond': {'tensile_strength': 200000000.0, 'cohesion': 150000000.0}}
    """
    if isinstance(source, os.PathLike):
        path = Path(source)
        try:
            text = path.read_text()
            return yaml.load(text, Loader=YamlLoader)  # a SafeLoader subclass
        except OSError as exc:
            if role is None:
                raise
            raise FileInputError(role, path, exc.strerror or str(exc)) from None
        except yaml.YAMLError as exc:
            if role is None:
                raise
            raise FileInputError(role, path, f"not valid YAML ({exc})") from None
    return yaml.load(source, Loader=YamlLoader)  # a SafeLoader subclass
