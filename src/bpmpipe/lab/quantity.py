"""Numbers typed with their unit, ``435kN/mm``, ``0.0023mm/kN``, ``1Hz``, read into SI.

A machine's stiffness and its compliance differ only in which way round the unit is,
and they are documented both ways; a bare number cannot say which was meant, so a
quantity here always carries its unit, and a unit of the wrong kind is an error that
names the option to use instead.
"""

import re

from bpmpipe.errors import InputError
from bpmpipe.lab.labdata import UNITS

_NUMBER = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(\S*)\s*$")
#: kinds of quantity: the unit is UNIT_A/UNIT_B of these kinds of UNITS (or a frequency)
RATIO_KINDS = {"stiffness": ("force", "length"), "compliance": ("length", "force")}
#: frequency units -> Hz
FREQUENCY = {"Hz": 1.0, "kHz": 1e3, "1/s": 1.0, "1/min": 1.0 / 60.0}


def _split(parameter, text):
    match = _NUMBER.match(str(text))
    if not match or not match.group(2):
        raise InputError(parameter, text, "give the number with its unit, e.g. 435kN/mm "
                         "(stiffness), 0.0023mm/kN (compliance) or 1Hz (rate)")
    return float(match.group(1)), match.group(2)


def _ratio_factor(unit, kind):
    top, _, bottom = unit.partition("/")
    a, b = RATIO_KINDS[kind]
    if top in UNITS[a] and bottom in UNITS[b]:
        return UNITS[a][top] / UNITS[b][bottom]
    return None


def parse_quantity(parameter, text, kind):
    """The SI value of ``text`` (e.g. ``"435kN/mm"``) as a quantity of ``kind``.

    Parameters
    ----------
    parameter : str
        The option or field, for messages.
    text : str
    kind : {"stiffness", "compliance", "rate", "force"}
        Stiffness in N/m, compliance in m/N, rate in Hz, force in N.

    Raises
    ------
    InputError
        No unit, an unknown unit, a unit of the other kind (a compliance given as a
        stiffness names ``--machine-compliance``, and the reverse), a value <= 0.
    """
    value, unit = _split(parameter, text)
    if kind == "rate":
        if unit not in FREQUENCY:
            raise InputError(parameter, text, f"a rate in {', '.join(FREQUENCY)}")
        factor = FREQUENCY[unit]
    elif kind == "force":
        if unit not in UNITS["force"]:
            raise InputError(parameter, text, f"a force in {', '.join(UNITS['force'])}")
        factor = UNITS["force"][unit]
    else:
        factor = _ratio_factor(unit, kind)
        if factor is None:
            other = "compliance" if kind == "stiffness" else "stiffness"
            if _ratio_factor(unit, other) is not None:
                example = "force/length, e.g. kN/mm" if kind == "stiffness" else \
                    "length/force, e.g. mm/kN"
                raise InputError(parameter, text,
                                 f"{unit} is a {other} unit; give it as "
                                 f"--machine-{other} {text} or as a {kind} ({example})")
            a, b = RATIO_KINDS[kind]
            raise InputError(parameter, text, f"a {kind} needs a unit {a}/{b}: "
                             f"{a} in {', '.join(UNITS[a])}, {b} in {', '.join(UNITS[b])}")
    if not value > 0:
        raise InputError(parameter, text, "must be > 0")
    return value * factor
