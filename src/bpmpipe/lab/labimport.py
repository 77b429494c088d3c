"""Import a raw machine record (load and displacement) into the lab data format.

A testing machine logs the load on its load cell and the stroke of its actuator.  The
stroke includes the machine's own deformation, F / k_m for a machine of stiffness k_m,
so the specimen's displacement is

    delta_specimen = (delta - delta_0) - (F - F_0) / k_m

(Hudson, Crouch & Fairhurst 1972, "Soft, stiff and servo-controlled testing machines",
Eng. Geol. 6, 155-189; Fairhurst & Hudson 1999, ISRM suggested method for the complete
stress-strain curve), counted from the first row.  A UCS or triaxial record becomes
axial stress F / (pi D^2 / 4) and axial strain delta_specimen / H; a Brazilian record
keeps the load and the corrected displacement (its strength needs only the peak load).
"""

import math

from bpmpipe.errors import InputError
from bpmpipe.lab.labdata import Curve, LabSpecimen, read_curve


def import_machine_curve(raw_path, *, specimen_id, test, time, load, displacement,
                         diameter, length, machine_stiffness=math.inf, lateral=None,
                         confining=None, delimiter=","):
    """Read a raw machine CSV and return a specimen of the lab data format (SI).

    Parameters
    ----------
    raw_path : str or Path
    specimen_id : str
    test : {"ucs", "triaxial", "bts"}
    time, load, displacement : dict
        Column specs ``{"column": name, "unit": unit}`` (optionally ``"sign": -1``); units
        from :data:`bpmpipe.lab.labdata.UNITS` (time, force, length).
    diameter, length : float
        Specimen diameter and height (thickness for a disc), in metres.
    machine_stiffness : float
        k_m in N/m; ``inf`` (default) applies no correction.
    lateral : dict, optional
        Column spec of a lateral strain column (strain unit).
    confining : float, optional
        Confining stress of a triaxial test (Pa).
    delimiter : str

    Raises
    ------
    InputError
        Non-positive dimensions or machine stiffness, a missing or extra confining stress.
    FileInputError
        A bad raw file (as :func:`bpmpipe.lab.labdata.read_curve`).
    """
    for name, value in (("diameter", diameter), ("length", length),
                        ("machine_stiffness", machine_stiffness)):
        if not value > 0:
            raise InputError(name, value, "must be > 0")
    if (test == "triaxial") != (confining is not None):
        raise InputError("confining", confining,
                         "give it for a triaxial test and only for a triaxial test")
    columns = {"time": time, "axial_load": load, "axial_displacement": displacement}
    if lateral is not None:
        columns["lateral_strain"] = lateral
    raw = read_curve(raw_path, columns, delimiter, f"raw record of {specimen_id!r}")
    force = raw["axial_load"]
    stroke = raw["axial_displacement"] - raw["axial_displacement"][0]
    specimen_disp = stroke - (force - force[0]) / machine_stiffness
    if test == "bts":
        out = {"time": raw["time"], "axial_load": force, "axial_displacement": specimen_disp}
        geometry = {"diameter": diameter, "thickness": length}
    else:
        out = {"time": raw["time"], "axial_stress": force / (math.pi * 0.25 * diameter**2),
               "axial_strain": specimen_disp / length}
        geometry = {"diameter": diameter, "height": length}
    if lateral is not None:
        out["lateral_strain"] = raw["lateral_strain"]
    return LabSpecimen(id=specimen_id, test=test, confining=confining, geometry=geometry,
                       curve=Curve(out))
