"""Pseudo-lab data whose effect is withheld: the calibrated model with hidden mechanisms
at hidden levels, written in the lab format, and its answer key written apart.

What makes the data a fair test of the diagnosis:

* the effect is switched on and the base factors are re-tuned so that the calibration
  targets (UCS, E) still hold, as for a signature (:func:`bpmpipe.effects.runs.
  measure_setting`): what is left to find is in the diagnostic features only;
* the packings have seeds no campaign uses (:data:`SEED_BASE` up), and by default the
  specimens have another resolution than the campaign's (:data:`RESOLUTION_FACTOR`), so
  the model that makes the data is never exactly the model that diagnoses them;
* lab-like noise is added to every curve (:data:`NOISE`), or, with ``raw``, the UCS and
  triaxial curves are logged through a testing machine (:func:`bpmpipe.lab.synthetic.
  record_of_curve`) and brought back by the importer of ``bpmpipe lab import``;
* nothing in the data set names the effect: ids, rock name and notes are neutral, the
  runs that made it are cached beside the answer key, and the answer key must not lie
  in the data set's folder (:func:`check_key_path`).

Besides the library's effects, pseudo-lab data can carry mechanisms the library does not
have (:data:`OUT_OF_LIBRARY`), for which the honest diagnosis is ``unexplained``.
"""

import json
import shutil
import tempfile
from pathlib import Path

import numpy as np

from bpmpipe.data.atomic import write_text_atomic
from bpmpipe.data.jsonable import plain
from bpmpipe.data.provenance import provenance
from bpmpipe.data.runfile import read_run
from bpmpipe.effects.registry import EFFECTS, PHYSICAL, Effect
from bpmpipe.effects.runs import RunStore, VirtualTest, measure_setting
from bpmpipe.errors import InputError
from bpmpipe.lab.labdata import MIN_ROWS, Curve, LabData, LabSpecimen, write_labdata
from bpmpipe.lab.labimport import import_machine_curve
from bpmpipe.lab.synthetic import MachineSpec, record_of_curve, write_machine_record
from bpmpipe.params import SPECS, resolve

#: packing seeds of pseudo-lab data start here (a campaign's seeds are far below)
SEED_BASE = 1_000_000
#: seeds of one data set: SEED_BASE + SEED_STRIDE * seed + replicate
SEED_STRIDE = 1000
#: default specimen resolution of pseudo-lab data: the campaign's / this (times this
#: when that would be below the smallest resolution allowed)
RESOLUTION_FACTOR = 1.1
#: lab-like noise of the curves: stress and load sd as a fraction of the peak, strain sd
NOISE = {"stress": 0.003, "strain": 5e-6}


def _grain_mix(params, eta):
    return {"specimen.radius_ratio": params["specimen.radius_ratio"] * (1.0 + eta)}


def _cement_width(params, eta):
    return {"bond.radius_multiplier": params["bond.radius_multiplier"]
            * (1.0 - CEMENT_NARROWING * eta)}


#: the cement bridges' radius at eta = 1, as a fraction less than the model's
CEMENT_NARROWING = 0.6

#: mechanisms only pseudo-lab data have: a wider grain-size mix than the model's, and
#: narrower cement bridges between the grains (the parallel bond's radius, which the
#: calibration keeps fixed: its cross-section sets how much of a bond's load is bending)
OUT_OF_LIBRARY = {
    "grain_mix": Effect("grain_mix", PHYSICAL,
                        "R_max / R_min of the packing times (1 + eta) (1)", 1.0,
                        "grain-size distribution: Potyondy & Cundall 2004 section 4.1",
                        _grain_mix),
    "cement_width": Effect("cement_width", PHYSICAL,
                           f"bond radius multiplier times (1 - {CEMENT_NARROWING:g} eta) (1)",
                           1.0, "parallel-bond radius lambda_bar R: Potyondy & Cundall 2004 "
                           "section 3.2", _cement_width),
}


def mechanism(name):
    """A library effect or an out-of-library mechanism, by name."""
    if name in EFFECTS:
        return EFFECTS[name]
    if name in OUT_OF_LIBRARY:
        return OUT_OF_LIBRARY[name]
    raise InputError("--effect", name, "known: " + ", ".join(sorted(EFFECTS)
                                                             + sorted(OUT_OF_LIBRARY)))


def synth_seeds(seed, replicates):
    """Packing seeds of a data set of ``seed`` with ``replicates`` specimens per test."""
    if seed < 0 or replicates < 1 or replicates > SEED_STRIDE:
        raise InputError("--replicates", replicates, f"must be in [1, {SEED_STRIDE}]"
                         if seed >= 0 else "with --seed >= 0")
    return [SEED_BASE + SEED_STRIDE * seed + k for k in range(replicates)]


def default_resolution(campaign_resolution):
    """The campaign's resolution / :data:`RESOLUTION_FACTOR`, or times it when that is
    below the smallest resolution the parameter table allows."""
    coarser = campaign_resolution / RESOLUTION_FACTOR
    return coarser if coarser >= SPECS["specimen.resolution"].low else \
        campaign_resolution * RESOLUTION_FACTOR


def check_key_path(key, out):
    """Refuse an answer key inside the folder of the data set ``out``."""
    folder = Path(out).resolve().parent
    if folder in Path(key).resolve().parents:
        raise InputError("--key", str(key), f"must not lie in the data set's folder "
                         f"{folder} (the diagnosis must never find it)")


def _noisy(rng, values, sd):
    return values + rng.normal(0.0, sd, len(values))


def _compression_specimen(ident, test, ds, geometry, rng, raw, folder):
    """A UCS or triaxial lab specimen from a run file's curves (compression positive,
    lateral expansion negative, as in the lab format)."""
    stress = ds["curve_axial_stress"].values
    strain = ds["curve_axial_strain"].values
    lateral = ds["curve_lateral_strain"].values
    confining = test.confining if test.kind == "triaxial" else None
    if raw:
        load_stress = stress - (confining or 0.0)  # the load cell reads the deviator
        record = record_of_curve(strain, load_stress, lateral, geometry["diameter"],
                                 geometry["height"], MachineSpec(seed=int(rng.integers(2**31))))
        path = folder / f"{ident}.raw.csv"
        write_machine_record(path, record)
        # force: the columns are the ones written here, so a plausibility check
        # refusing the record (a load falling by more than 20 % before its peak, say)
        # meets a strange curve of the model, not a wrong column, the case in which an
        # engineer confirms the import with --force
        specimen = import_machine_curve(
            path, specimen_id=ident, test=test.kind, time={"column": "time_s", "unit": "s"},
            load={"column": "load_kN", "unit": "kN"},
            displacement={"column": "stroke_mm", "unit": "mm"},
            circumference={"column": "chain_mm", "unit": "mm"},
            diameter=geometry["diameter"], length=geometry["height"],
            machine_compliance=MachineSpec().compliance, rate=MachineSpec().rate,
            confining=confining, force=True)
        if confining:
            specimen.curve.columns["axial_stress"] = \
                specimen.curve.columns["axial_stress"] + confining
        return specimen
    peak = float(np.max(stress))
    columns = {"time": ds["curve_time"].values,
               "axial_stress": _noisy(rng, stress, NOISE["stress"] * peak),
               "axial_strain": _noisy(rng, strain, NOISE["strain"]),
               "lateral_strain": _noisy(rng, lateral, NOISE["strain"])}
    return LabSpecimen(ident, test.kind, confining=confining, geometry=dict(geometry),
                       curve=Curve(columns))


def _bts_specimen(ident, ds, geometry, rng):
    load = ds["curve_load"].values
    columns = {"time": ds["curve_time"].values,
               "axial_load": _noisy(rng, load, NOISE["stress"] * float(np.max(load))),
               "axial_displacement": ds["curve_displacement"].values}
    return LabSpecimen(ident, "bts", geometry=dict(geometry), curve=Curve(columns))


def _specimens(store, params, seeds, tests, seed, raw, folder):
    """The lab specimens of the runs at ``params`` on ``seeds``, with noise drawn from
    ``seed``; raw records go to ``folder``.  A failed run, or one whose curve has fewer
    samples than a lab curve needs (:data:`~bpmpipe.lab.labdata.MIN_ROWS`: a specimen
    that broke at the first sample, an invalid test a lab would discard), is a specimen
    the lab lost; the second list says which and why (for the answer key)."""
    rng = np.random.default_rng([SEED_BASE, seed])
    specimens, lost = [], []
    for test in tests:
        for k, packing in enumerate(seeds, start=1):
            run_params = {**params, "specimen.seed": packing}
            ds = read_run(store.run_path(test, run_params))
            ident = f"{test.label}-{k:02d}"
            if ds.attrs.get("status", "done") != "done":
                lost.append({"specimen": ident, "reason": "the run failed"})
                continue
            samples = ds["curve_load" if test.kind == "bts" else "curve_axial_stress"].size
            if samples < MIN_ROWS:
                lost.append({"specimen": ident, "reason": f"a curve of {samples} "
                             f"samples; a lab curve needs {MIN_ROWS}"})
                continue
            attrs = store.specimen(resolve(test.settings().items(),
                                           base=run_params)).attrs
            if test.kind == "bts":
                geometry = {"diameter": attrs["diameter"], "thickness": attrs["height"]}
                specimens.append(_bts_specimen(ident, ds, geometry, rng))
            else:
                geometry = {"diameter": attrs["diameter"], "height": attrs["height"]}
                specimens.append(_compression_specimen(
                    ident, test, ds, geometry, rng, raw, folder))
    return specimens, lost


def synth_lab(model, setting, tests, *, replicates, seed, out, key, resolution=None,
              raw=False, progress=None):
    """Write pseudo-lab data of ``model`` (a :class:`~bpmpipe.effects.measure.
    CalibratedModel`) with the mechanisms of ``setting`` on, and its answer key.

    Parameters
    ----------
    setting : sequence of (str, float)
        Mechanism names (library effects or :data:`OUT_OF_LIBRARY`) and levels; empty
        for a control.
    tests : sequence of VirtualTest
    replicates : int
        Specimens per test.
    seed : int
        Chooses the packing seeds (:func:`synth_seeds`) and the noise.
    out : Path
        The data set (YAML) to write; its curves go beside it.
    key : Path
        The answer key (JSON) to write, outside ``out``'s folder; the runs that made the
        data are cached in ``<key>.runs/``.
    resolution : float, optional
        Specimen resolution; default the campaign's / :data:`RESOLUTION_FACTOR`.
    raw : bool
        Bring UCS and triaxial curves in as raw machine records.

    Returns
    -------
    dict
        The answer key.
    """
    out, key = Path(out), Path(key)
    check_key_path(key, out)
    entries = tuple((mechanism(name), float(eta)) for name, eta in setting)
    for entry, eta in entries:
        entry.check_level(eta)
    seeds = synth_seeds(seed, replicates)
    if resolution is None:
        resolution = default_resolution(model.params["specimen.resolution"])
    params = resolve([("specimen.resolution", resolution)], base=model.params)
    store = RunStore(Path(f"{key}.runs"), progress=progress)
    base = measure_setting(store, params, (), seeds, [VirtualTest("ucs")])
    made = measure_setting(store, params, entries, seeds, tests, wanted=base.targets,
                           tolerances=model.tolerances) if entries else \
        measure_setting(store, params, (), seeds, tests)
    out.parent.mkdir(parents=True, exist_ok=True)
    # raw records are made in a staging folder that replaces ``raw/`` only once every
    # specimen is made; the folder it replaces is removed once the data set and its key
    # are written, and put back if they fail: a case that fails leaves raw/ as it was
    staging = Path(tempfile.mkdtemp(prefix=".raw.", suffix=".partial", dir=out.parent)) \
        if raw else None
    final, replaced, placed = out.parent / "raw", None, False
    try:
        specimens, lost = _specimens(store, made.params, seeds, tests, seed, raw, staging)
        if raw:
            if final.exists():
                replaced = final.rename(staging.with_suffix(".replaced"))
            staging.rename(final)
            placed = True
            for specimen in specimens:  # the import record names the file where it lies
                info = specimen.curve.info
                if "raw" in info:
                    info["raw"] = str(final / Path(info["raw"]).name)
        data = LabData(rock=f"pseudo-lab rock {seed}", specimens=specimens,
                       source="bpmpipe synth-lab", notes="")
        answer = {"mechanisms": [{"name": e.name, "in_library": e.name in EFFECTS, "eta": eta}
                                 for e, eta in entries],
                  "verdict": "+".join(e.name for e, _ in entries) or "none",
                  "seeds": seeds, "resolution": resolution, "raw": raw, "lost": lost,
                  "tests": [t.label for t in tests],
                  "retune": {"strength_factor": made.strength_factor,
                             "modulus_factor": made.modulus_factor,
                             "target_errors": made.target_errors},
                  "data": str(out), "provenance": provenance(params, seed=seed)}
        write_labdata(data, out)
        write_text_atomic(key, json.dumps(plain(answer), indent=2) + "\n")
    except BaseException:
        if placed:
            shutil.rmtree(final, ignore_errors=True)
        if replaced is not None:
            replaced.rename(final)
            replaced = None
        raise
    finally:
        for folder in (staging, replaced):
            if folder is not None:
                shutil.rmtree(folder, ignore_errors=True)
    if progress:
        progress(f"synth-lab: {len(specimens)} specimens written to {out}")
    return answer
