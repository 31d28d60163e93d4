"""A table's metadata: the JSON file beside a sweep's CSV (``study.csv.json`` for
``study.csv``, :func:`metadata_path`) that says what made the table and which CSV it is.

It holds :func:`record`: ``format``, ``study`` (:meth:`Study.describe`), ``seed``,
``versions`` (adsmc, numpy, pinocchio, and mujoco for a MuJoCo plant), ``plant`` (the base
plant's :meth:`adsmc.sim.plants.Plant.describe`), ``gains`` (each controller's, the
study's constant gains included; a gain the study samples is a column of the table
instead), ``sources`` (the SHA-256 of each file the robot is read from: its robot file,
URDF or MJCF and what an MJCF includes), ``columns`` and ``units`` (each joint's position unit, ``rad`` or ``m``: its
metrics are in rad or m, N·m or N); then ``csv``, the :func:`fingerprint` (``sha256``, ``bytes``,
``rows``) of the CSV it describes, and ``csv_before``, that of the CSV it replaces (or
null). A sweep writes the metadata, then the CSV, each atomically, and once it ends the
metadata again without ``csv_before`` (:func:`adsmc.studies.sweeps.table.write_table`): a
process killed at any point leaves a CSV that ``csv`` or ``csv_before`` names, and a CSV
edited, truncated or swapped afterwards is told apart. A resume takes a table only with
metadata of the very same record (:func:`read_metadata`); the versions included, so
that no table mixes rows of two releases' arithmetic.
"""

from __future__ import annotations

import hashlib
import inspect
import json
import os
from pathlib import Path

import numpy as np

from ...checks import shown
from ...controllers import controller_class
from ...errors import StudyError
from ...io import json_ready, read_input
from ...robots import source_files
from .study import Study

__all__ = ["FORMAT", "LEFT", "fingerprint", "metadata_path", "metadata_text", "read_metadata", "record", "study_inputs"]

#: the ``format`` of a table's metadata
FORMAT = "adsmc sweep table 3"
#: how a refused resume ends: what happened to the files, and what to do
LEFT = "the table and its metadata are left as they are (choose another output, or remove both to start again)"
_COMPARED = ("format", "study", "seed", "plant", "gains", "versions", "sources", "columns", "units")


def _versions(study: Study) -> dict:
    import pinocchio

    from ... import __version__

    found = {"adsmc": __version__, "numpy": np.__version__, "pinocchio": pinocchio.__version__}
    if study.plant != "pinocchio":
        import mujoco

        found["mujoco"] = mujoco.__version__
    return found


def record(study: Study, seed: int, columns, sources: list, plant: dict, gains: dict) -> dict:
    """What makes a table (module doc), as plain JSON data: the study, the seed, this
    process's versions, the robot's ``sources`` ((label, path) pairs: what each holds
    now), the base plant's description, the controllers' gains, and the table's
    :class:`~adsmc.studies.sweeps.table.Columns` (names, joints' units)."""
    data = {"format": FORMAT, "study": study.describe(), "seed": int(seed), "versions": _versions(study),
            "sources": {label: hashlib.sha256(Path(path).read_bytes()).hexdigest() for label, path in sources},
            "plant": plant, "gains": gains, "columns": list(columns.names), "units": dict(zip(columns.joints, columns.units))}
    return json.loads(json.dumps(json_ready(data), allow_nan=False))


def metadata_path(out) -> Path:
    """The metadata file of the table ``out``: ``<out>.json`` (``study.csv.json``), a name
    no other output of a sweep has (they replace the suffix)."""
    out = Path(out)
    return out.with_name(out.name + ".json")


def fingerprint(data: bytes) -> dict:
    """What the metadata records of a CSV's bytes: their SHA-256, their count, and the
    rows (the lines after the header)."""
    return {"sha256": hashlib.sha256(data).hexdigest(), "bytes": len(data), "rows": max(data.count(b"\n") - 1, 0)}


def metadata_text(record: dict, csv: dict, csv_before: dict | None) -> str:
    """The metadata file's text: ``record`` and the fingerprints, sorted, indented."""
    return json.dumps({**record, "csv": csv, "csv_before": csv_before}, indent=2, sort_keys=True) + "\n"


class _Refused(Exception):
    """The metadata is no regular file (:func:`adsmc.io.read_input`)."""


def _unique_keys(pairs) -> dict:
    keys = [key for key, _ in pairs]
    twice = next((key for key in keys if keys.count(key) > 1), None)
    if twice is not None:
        raise ValueError(f"the key {shown(twice)} twice in one object")
    return dict(pairs)


def _no_constant(name: str):
    raise ValueError(f"{name}, which is no JSON number")


def as_data(value):
    """``value`` (parsed JSON) compared as data: a number is a number whether written 2
    or 2.0, and a bool is not a number."""
    if isinstance(value, bool):
        return ("bool", value)
    if isinstance(value, (int, float)):
        return ("number", float(value))
    if isinstance(value, list):
        return [as_data(x) for x in value]
    if isinstance(value, dict):
        return {key: as_data(x) for key, x in value.items()}
    return value


def _difference(there, here, where: str):
    """The first place where two JSON values differ as data: (where, there, here), or None."""
    if isinstance(there, dict) and isinstance(here, dict):
        for key in sorted(set(there) | set(here)):
            if key not in there or key not in here:
                return f"{where}.{key}", there.get(key, _ABSENT), here.get(key, _ABSENT)
            found = _difference(there[key], here[key], f"{where}.{key}")
            if found:
                return found
        return None
    if isinstance(there, list) and isinstance(here, list) and len(there) == len(here):
        return next(filter(None, (_difference(a, b, f"{where}[{i}]") for i, (a, b) in enumerate(zip(there, here)))), None)
    return None if as_data(there) == as_data(here) else (where, there, here)


_ABSENT = object()


def _shown(value, width: int = 80) -> str:
    """``value`` as JSON on one line, cut to ``width`` characters."""
    text = "absent" if value is _ABSENT else json.dumps(value, sort_keys=True)
    return text if len(text) <= width else text[: width - 3] + "..."


def _is_fingerprint(value) -> bool:
    def count(x):
        return isinstance(x, int) and not isinstance(x, bool) and x >= 0

    return (isinstance(value, dict) and set(value) == {"sha256", "bytes", "rows"} and isinstance(value["sha256"], str)
            and len(value["sha256"]) == 64 and set(value["sha256"]) <= set("0123456789abcdef")
            and count(value["bytes"]) and count(value["rows"]))


def read_metadata(path: Path, table: Path, expected: dict) -> dict:
    """The metadata at ``path`` of the CSV ``table``, checked: the JSON a sweep writes
    (an object of exactly its keys, no key twice, no NaN, fingerprints where they go)
    holding the very record ``expected`` (:func:`record`), compared as data.

    Raises
    ------
    StudyError
        One line naming the file and the first thing that differs or is wrong.
    """
    if not os.path.exists(path):  # a dangling symlink included
        raise StudyError(f"{path}: missing: {table} is resumed only with the metadata a sweep writes beside it; {LEFT}")
    try:
        data = json.loads(read_input(path, "the metadata", _Refused).decode("utf-8"), object_pairs_hook=_unique_keys,
                          parse_constant=_no_constant)
    except _Refused as refused:
        raise StudyError(f"{refused}; {LEFT}") from None
    except UnicodeDecodeError:
        raise StudyError(f"{path}: not UTF-8 text, so no metadata of a sweep; {LEFT}") from None
    except (ValueError, RecursionError) as error:
        reason = " ".join(str(error).split()) or "nested too deeply"
        raise StudyError(f"{path}: not the JSON a sweep writes ({reason}); {LEFT}") from None
    keys = sorted({*expected, "csv", "csv_before"})
    if not isinstance(data, dict) or sorted(data) != keys:
        got = (", ".join(json.dumps(key)[1:-1] for key in sorted(data))[:200] or "none" if isinstance(data, dict)
               else f"a JSON {type(data).__name__}")
        raise StudyError(f"{path}: expected an object of the keys {', '.join(keys)}; got {got}; {LEFT}")
    for key in ("csv", "csv_before"):
        if not (_is_fingerprint(data[key]) or key == "csv_before" and data[key] is None):
            what = "{sha256, bytes, rows} of a CSV" + (" or null" if key == "csv_before" else "")
            raise StudyError(f"{path}: {key} must be {what}, got {_shown(data[key])}; {LEFT}")
    for key in _COMPARED:
        found = _difference(data[key], expected[key], key)
        if found:
            raise StudyError(f"{path}: {found[0]} is {_shown(found[1])} there and {_shown(found[2])} in this sweep: the "
                             f"table was made by another study, seed, robot file, plant, gains or versions; {LEFT}")
    return data


def study_inputs(study: Study, robot) -> list:
    """The files a study of the base scenario's ``robot`` is read from, as (label, path):
    none may be an output, and the table records what each holds (a resumed sweep refuses
    changed ones): the robot's, the trajectory (the study's or its robot file's) and the
    Python file of each user's controller."""
    trajectory = study.trajectory or getattr(robot, "scenario", {}).get("trajectory")
    files = source_files(robot) + ([("the trajectory", trajectory)] if trajectory else [])
    for name in study.controllers:  # a user's class: the file of its code
        source = _source_of(controller_class(name))
        files += [(f"the controller {name}", source)] if source else []
    return files


def _source_of(controller: type) -> str | None:
    """The Python file of a user's ``controller`` class; None for one of adsmc's own
    (the record has adsmc's version) or one without a file."""
    if controller.__module__.split(".")[0] == "adsmc":
        return None
    try:
        return inspect.getsourcefile(controller)
    except TypeError:  # defined in no file (a notebook's cell, the interpreter)
        return None
