"""Resuming a sweep trusts nothing in its table or in its metadata: every corruption is
refused with one line naming the file and the first bad line or what differs, both files
are left byte for byte as they were, and nothing else is written; a table a killed sweep
left is resumed whatever the moment it was killed; a second writer on the same output is
refused.

(A truncated last row, a garbage row, a dropped column or an unknown controller had ended
in a traceback; a sample beyond --samples or a duplicated one had been merged silently;
two sweeps on one output had lost rows.)
"""

import json
import os
import signal
import subprocess
import sys
import time

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import adsmc
from adsmc.io import exclusive, write_atomic
from adsmc.studies.sweeps import Study, sweep
from adsmc.studies.sweeps.metadata import fingerprint, metadata_text
from adsmc.studies.sweeps.sampling import sample_parameters

from conftest import run_cli

STUDY = Study.default("PaperTwoDof", duration=0.1)
SAMPLES, SEED = 3, 2
LEFT = "the table and its metadata are left as they are (choose another output, or remove both to start again)"


@pytest.fixture(scope="module")
def whole(tmp_path_factory) -> tuple:
    """A whole table of 3 samples of two controllers and its metadata: line 1 the
    columns, lines 2-7 the rows (sample 0 adsmc, 0 smc, 1 adsmc, ...)."""
    out = tmp_path_factory.mktemp("whole") / "s.csv"
    sweep(STUDY, SAMPLES, SEED, out=out, workers=1, progress=False, plot=False)
    return out.read_bytes(), (out.parent / "s.csv.json").read_bytes()


@pytest.fixture(scope="module")
def table(whole) -> bytes:
    return whole[0]


def lines(data: bytes) -> list:
    return data.decode().split("\n")


def edited(data: bytes, edit) -> bytes:
    rows = lines(data)
    edit(rows)
    return "\n".join(rows).encode()


def replace_field(rows, line, column, value):
    header = rows[0].split(",")
    fields = rows[line - 1].split(",")
    fields[header.index(column)] = value
    rows[line - 1] = ",".join(fields)


def drop_column(rows, column):
    index = rows[0].split(",").index(column)
    for i in range(len(rows) - 1):
        fields = rows[i].split(",")
        del fields[index]
        rows[i] = ",".join(fields)


CORRUPTIONS = {
    # name: (edit of the line list, the bad line, what the message says)
    "truncated last row": (lambda r: r.__setitem__(6, r[6][: len(r[6]) // 2]), 7, "expected 32 fields"),
    "garbage row": (lambda r: r.insert(7, "this is not a row"), 8, "expected 32 fields, got 1"),
    "dropped column": (lambda r: drop_column(r, "mse_base_yaw"), 1, "expected the columns"),
    "unknown controller": (lambda r: replace_field(r, 4, "controller", "pid"), 4,
                           "the controller must be one of adsmc, smc, got 'pid'"),
    "sample beyond --samples": (lambda r: [replace_field(r, n, "sample", "7") for n in (6, 7)], 6,
                                "the sample must be an integer in [0, 3) (--samples 3), got '7'"),
    "negative sample": (lambda r: replace_field(r, 2, "sample", "-1"), 2, "got '-1'"),
    "sample with a sign": (lambda r: replace_field(r, 2, "sample", "+0"), 2, "got '+0'"),
    "duplicated sample": (lambda r: r.insert(7, r[6]), 8, "sample 2 of smc is there twice (line 6 too)"),
    "incomplete sample": (lambda r: r.pop(3), 4, "sample 1 has rows for smc only"),
    "text in a metric": (lambda r: replace_field(r, 5, "rmse_elbow", "small"), 5, "column rmse_elbow must be a number, got 'small'"),
    "spaces in a metric": (lambda r: replace_field(r, 5, "rmse_elbow", " 0.1"), 5, "got ' 0.1'"),
    # spellings Python's float() and int() accept and the table never writes
    "other digits": (lambda r: replace_field(r, 5, "rmse_elbow", "\uff11"), 5, "got '\uff11'"),
    "upper-case exponent": (lambda r: replace_field(r, 5, "rmse_elbow", "1E5"), 5, "got '1E5'"),
    "Infinity": (lambda r: replace_field(r, 5, "settling_time_elbow", "-Infinity"), 5, "got '-Infinity'"),
    "overflowing": (lambda r: replace_field(r, 5, "rmse_elbow", "1e999"), 5, "got '1e999'"),
    "leading zero": (lambda r: replace_field(r, 2, "sample", "00"), 2, "got '00'"),
    # tables the sweep did not write itself
    "rows in another order": (lambda r: r.__setitem__(slice(1, 7), r[1:7][::-1]), 2,
                              "not written as a sweep writes its tables"),
    "a quoted field": (lambda r: r.__setitem__(3, '"1",' + r[3].split(",", 1)[1]), 4, "not written as a sweep writes"),
    "no last line break": (lambda r: r.pop(), 7, "not written as a sweep writes"),
    "a space in the header": (lambda r: r.__setitem__(0, r[0].replace(",", ", ", 1)), 1, "expected the columns"),
    "line ends of Windows": (lambda r: r.__setitem__(slice(0, None), [x + "\r" for x in r]), 1,
                             "a carriage return: a sweep ends its lines with \\n"),
    "fabricated parameters": (lambda r: replace_field(r, 2, "a1", "1.0"), 2, "sample 0's a1 = 1.0 is not the"),
    "unterminated quote": (lambda r: r.insert(7, '1,adsmc,"never closed'), 8, "not CSV: unexpected end of data"),
}


def assert_refused(tmp_path, data: bytes, metadata: bytes | None, where: str, fragment: str):
    """Resuming the table ``data`` with ``metadata`` beside it (None: none) is refused in
    one line that starts with ``where`` (``line N`` of the table, or ``metadata``) and
    holds ``fragment``, and the files stay as they were."""
    out, beside = tmp_path / "s.csv", tmp_path / "s.csv.json"
    out.write_bytes(data)
    if metadata is not None:
        beside.write_bytes(metadata)
    with pytest.raises(adsmc.StudyError) as caught:
        sweep(STUDY, SAMPLES, SEED, out=out, workers=1, progress=False)
    message = str(caught.value)
    start = f"{beside}: " if where == "metadata" else f"{out}, {where}: " if where.startswith("line") else f"{out}: "
    assert message.startswith(start) and fragment in message and "\n" not in message, message
    assert out.read_bytes() == data and (metadata is None or beside.read_bytes() == metadata)
    expected = ["s.csv"] + (["s.csv.json"] if metadata is not None else [])
    assert sorted(p.name for p in tmp_path.iterdir()) == expected  # no figure, Parquet, lock or temporary
    return message


@pytest.mark.parametrize("name", list(CORRUPTIONS))
def test_a_corrupted_table_is_refused_naming_its_first_bad_line(tmp_path, whole, name):
    edit, line, fragment = CORRUPTIONS[name]
    message = assert_refused(tmp_path, edited(whole[0], edit), whole[1], f"line {line}", fragment)
    assert message.endswith(LEFT)


@pytest.mark.parametrize("data, line, fragment", [
    (b"", 1, "expected the columns sample, controller, error, flags, a1"),
    (b"\xff\xfesample", 1, "not UTF-8 text"),
    (None, 4, "not UTF-8 text"),  # a bad byte in line 4 of the real table
    (None, 3, "a NUL byte, which no table holds"),
])
def test_bytes_that_are_not_a_text_table_are_refused(tmp_path, whole, data, line, fragment):
    if data is None:
        rows = whole[0].split(b"\n")
        rows[line - 1] = rows[line - 1][:10] + (b"\xc3\x28" if "UTF-8" in fragment else b"\x00") + rows[line - 1][10:]
        data = b"\n".join(rows)
    assert_refused(tmp_path, data, whole[1], f"line {line}", fragment)


@pytest.mark.parametrize("edit", [
    lambda r: r.__setitem__(slice(5, 7), []),  # the last sample dropped whole: what is left is a table
    lambda r: replace_field(r, 3, "rmse_elbow", repr(float(r[2].split(",")[12]) * 1.01)),  # a number changed
])
def test_a_table_changed_after_its_metadata_was_written_is_refused(tmp_path, whole, edit):
    """What is left is a table as a sweep writes them, but not the one its metadata names."""
    message = assert_refused(tmp_path, edited(whole[0], edit), whole[1], "table", "not the table s.csv.json names (6 rows, ")
    assert "edited, truncated or replaced after the sweep wrote it" in message


def test_another_studys_table_under_this_metadata_is_refused(tmp_path, whole):
    other = sweep(STUDY, SAMPLES, 5, workers=1, progress=False).csv().encode()  # a sweep of another seed: its own rows
    assert_refused(tmp_path, other, whole[1], "line 2", "sample 0's a1 = ")


def test_the_table_of_an_earlier_release_is_refused_saying_what_to_do(tmp_path, whole):
    earlier = b'# adsmc sweep {"seed": 2, "study": {}}\n' + whole[0]
    for metadata in (None, whole[1]):
        message = assert_refused(tmp_path, earlier, metadata, "table", "a table of an earlier adsmc release")
        assert message.endswith("it keeps the study in s.csv.json beside the table; the file is left as it is "
                                "(choose another output, or remove it to start again)")
        for path in tmp_path.iterdir():
            path.unlink()


def metadata_edit(metadata: bytes, edit) -> bytes:
    data = json.loads(metadata)
    edit(data)
    return json.dumps(data, indent=2).encode()


def put(data, path, value):
    *keys, last = path
    for key in keys:
        data = data[key]
    data[last] = value


METADATA = {
    # name: (the metadata's bytes from the whole table's, what the message says)
    "missing": (None, "missing: "),
    "not JSON": (lambda m: b"{not json", "not the JSON a sweep writes (Expecting property name"),
    "not UTF-8": (lambda m: b"\xff" + m, "not UTF-8 text"),
    "empty": (lambda m: b"", "not the JSON a sweep writes (Expecting value: line 1 column 1"),
    "a list": (lambda m: b"[1, 2]", "expected an object of the keys columns, csv, csv_before, format, gains, plant, "
                                    "seed, sources, study, units, versions; got a JSON list"),
    "an extra key": (lambda m: metadata_edit(m, lambda d: d.update(note="mine")), "got columns, csv, csv_before, "
                     "format, gains, note, plant"),
    "a key missing": (lambda m: metadata_edit(m, lambda d: d.pop("gains")), "got columns, csv, csv_before, format, plant"),
    "a key twice": (lambda m: m.replace(b'"seed": 2', b'"seed": 5, "seed": 2'), "the key 'seed' twice in one object"),
    "NaN": (lambda m: m.replace(b'"seed": 2', b'"seed": NaN'), "NaN, which is no JSON number"),
    "a seed in a string": (lambda m: m.replace(b'"seed": 2', b'"seed": "2"'), 'seed is "2" there and 2 in this sweep'),
    "a bool for the seed": (lambda m: m.replace(b'"seed": 2', b'"seed": true'), "seed is true there and 2 in this"),
    "another seed": (lambda m: m.replace(b'"seed": 2', b'"seed": 9'), "seed is 9 there and 2 in this sweep: the table "
                     "was made by another study, seed, robot file, plant, gains or versions"),
    "another study": (lambda m: metadata_edit(m, lambda d: put(d, ["study", "duration"], 0.2)),
                      "study.duration is 0.2 there and 0.1 in this sweep"),
    "another parameter": (lambda m: metadata_edit(m, lambda d: put(d, ["study", "parameters"], {"table1": 0.5})),
                          "study.parameters.table1 is 0.5 there and 1.0"),
    "an extra key in the study": (lambda m: metadata_edit(m, lambda d: put(d, ["study", "samples"], 3)),
                                  "study.samples is 3 there and absent in this sweep"),
    "another plant": (lambda m: metadata_edit(m, lambda d: put(d, ["plant", "substeps"], 4)),
                      "plant.substeps is 4 there and 1 in this sweep"),
    "other gains": (lambda m: metadata_edit(m, lambda d: put(d, ["gains", "adsmc", "delta"], [16.0, 15.0])),
                    "gains.adsmc.delta[0] is 16.0 there and 15.0 in this sweep"),
    "gains of another length": (lambda m: metadata_edit(m, lambda d: put(d, ["gains", "smc", "c"], [4.0])),
                                "gains.smc.c is [4.0] there and [4.0, 4.0] in this sweep"),
    "another numpy": (lambda m: metadata_edit(m, lambda d: put(d, ["versions", "numpy"], "1.0.0")),
                      'versions.numpy is "1.0.0" there and "'),
    "another format": (lambda m: metadata_edit(m, lambda d: put(d, ["format"], "adsmc sweep table 1")),
                       'format is "adsmc sweep table 1" there and "adsmc sweep table 3" in this sweep'),
    "other columns": (lambda m: metadata_edit(m, lambda d: d["columns"].reverse()), 'columns[0] is "saturation_elbow"'),
    "other units": (lambda m: metadata_edit(m, lambda d: put(d, ["units", "elbow"], "m")), 'units.elbow is "m" there and "rad" in'),
    "a fingerprint that is none": (lambda m: metadata_edit(m, lambda d: put(d, ["csv", "sha256"], "x" * 64)),
                                   "csv must be {sha256, bytes, rows} of a CSV, got {"),
    "a negative count": (lambda m: metadata_edit(m, lambda d: put(d, ["csv", "rows"], -6)), "csv must be {sha256"),
    "a bool for a count": (lambda m: metadata_edit(m, lambda d: put(d, ["csv", "bytes"], True)), "csv must be"),
    "a number before": (lambda m: metadata_edit(m, lambda d: put(d, ["csv_before"], 5)),
                        "csv_before must be {sha256, bytes, rows} of a CSV or null, got 5"),
    "another table's fingerprint": (lambda m: metadata_edit(m, lambda d: put(d, ["csv"], fingerprint(b"x\n"))),
                                    "not the table s.csv.json names (0 rows, 2 bytes"),
}


@pytest.mark.parametrize("name", list(METADATA))
def test_corrupted_or_foreign_metadata_is_refused_saying_what_differs(tmp_path, whole, name):
    make, fragment = METADATA[name]
    where = "table" if "not the table" in fragment else "metadata"
    message = assert_refused(tmp_path, whole[0], None if make is None else make(whole[1]), where, fragment)
    assert message.endswith(LEFT)


def test_the_metadata_of_another_sweep_beside_the_table_is_refused(tmp_path, whole):
    elsewhere = tmp_path / "other"
    elsewhere.mkdir()
    sweep(Study.default("PaperTwoDof", duration=0.2), SAMPLES, SEED, out=elsewhere / "o.csv", workers=1, progress=False,
          plot=False)
    foreign = (elsewhere / "o.csv.json").read_bytes()
    target = tmp_path / "t"
    target.mkdir()
    assert_refused(target, whole[0], foreign, "metadata", "study.duration is 0.2 there and 0.1 in this sweep")


def test_metadata_that_is_a_directory_fifo_or_symlink_loop_is_refused_before_any_work(tmp_path, whole):
    out, beside = tmp_path / "s.csv", tmp_path / "s.csv.json"
    out.write_bytes(whole[0])
    for make, what in ((os.mkdir, "it is a directory, not a regular file"), (os.mkfifo, "it is a FIFO, not a regular file"),
                       (lambda p: os.symlink(p, p), "a symlink loop")):
        make(beside)
        with pytest.raises(adsmc.OutputError) as caught:
            sweep(STUDY, SAMPLES, SEED, out=out, workers=1, progress=False)
        assert str(caught.value) == f"cannot write {beside}: {what}"
        assert out.read_bytes() == whole[0]
        beside.rmdir() if beside.is_dir() and not beside.is_symlink() else beside.unlink()


def test_metadata_through_a_symlink_is_read_and_written_through_it(tmp_path, whole):
    out, beside, kept = tmp_path / "s.csv", tmp_path / "s.csv.json", tmp_path / "kept.json"
    out.write_bytes(whole[0])
    beside.symlink_to("nowhere.json")  # a symlink to nothing is no metadata
    assert_refused_message = pytest.raises(adsmc.StudyError, match=r"s\.csv\.json: missing: ")
    with assert_refused_message:
        sweep(STUDY, SAMPLES, SEED, out=out, workers=1, progress=False)
    beside.unlink()
    kept.write_bytes(whole[1])
    beside.symlink_to(kept.name)
    resumed = sweep(STUDY, SAMPLES, SEED, out=out, workers=1, progress=False, plot=False)
    assert resumed.csv().encode() == out.read_bytes() == whole[0]
    assert beside.is_symlink() and kept.read_bytes() == whole[1]  # the same sweep: the same bytes


def test_the_command_line_refuses_a_corrupted_table_in_one_line(tmp_path, whole):
    out = tmp_path / "s.csv"
    data = edited(whole[0], CORRUPTIONS["duplicated sample"][0])
    out.write_bytes(data)
    (tmp_path / "s.csv.json").write_bytes(whole[1])
    result = run_cli("sweep", "PaperTwoDof", "--samples", 3, "--seed", 2, "--duration", 0.1, "--out", out, "--workers", 1)
    assert result.returncode == 2 and result.stderr.count("\n") == 1
    assert result.stderr.startswith(f"adsmc: error: {out}, line 8: sample 2 of smc is there twice")
    assert out.read_bytes() == data


def test_a_whole_table_resumes_unchanged(tmp_path, whole):
    out = tmp_path / "s.csv"
    out.write_bytes(whole[0])
    (tmp_path / "s.csv.json").write_bytes(whole[1])
    result = sweep(STUDY, SAMPLES, SEED, out=out, workers=1, progress=False, plot=False)
    assert out.read_bytes() == whole[0] and result.csv().encode() == whole[0]
    assert (tmp_path / "s.csv.json").read_bytes() == whole[1]


def test_the_metadata_says_what_made_the_table(whole):
    metadata = json.loads(whole[1])
    assert metadata["study"] == STUDY.describe() and metadata["seed"] == SEED
    assert metadata["csv"] == fingerprint(whole[0]) and metadata["csv"]["rows"] == 6 and metadata["csv_before"] is None
    assert metadata["columns"] == whole[0].decode().split("\n")[0].split(",")
    assert metadata["plant"]["engine"] == "pinocchio" and metadata["versions"]["numpy"] == __import__("numpy").__version__
    assert metadata["gains"]["adsmc"]["delta"] == [15.0, 15.0] and metadata["gains"]["smc"]["f_half"][0] > 0
    assert "mujoco" not in metadata["versions"]


def test_a_table_whose_metadata_wrote_whole_numbers_as_ints_resumes(tmp_path):
    """``"duration": 1`` (a study file's ``duration = 1``) is the same study as ``1.0``."""
    out, study = tmp_path / "s.csv", Study.default("PaperTwoDof", duration=1)
    written = sweep(study, 1, out=out, workers=1, progress=False, plot=False)
    beside = tmp_path / "s.csv.json"
    assert '"duration": 1.0' in beside.read_text()
    beside.write_text(beside.read_text().replace('"duration": 1.0', '"duration": 1'), encoding="utf-8")
    assert sweep(study, 1, out=out, workers=1, progress=False, plot=False).csv() == written.csv()


def test_a_sweep_killed_between_its_two_writes_resumes(tmp_path, whole):
    """The metadata is written first: killed before the table's write, the sweep leaves
    the table it had, which the metadata names as the one before."""
    out, beside = tmp_path / "s.csv", tmp_path / "s.csv.json"
    start = sweep(STUDY, 2, SEED, out=out, workers=1, progress=False, plot=False)
    assert fingerprint(out.read_bytes())["rows"] == 4
    recorded = json.loads(beside.read_bytes())
    record = {key: value for key, value in recorded.items() if key not in ("csv", "csv_before")}
    write_atomic(beside, metadata_text(record, fingerprint(whole[0]), fingerprint(start.csv().encode())))
    resumed = sweep(STUDY, SAMPLES, SEED, out=out, workers=1, progress=False, plot=False)
    assert out.read_bytes() == resumed.csv().encode() == whole[0] and beside.read_bytes() == whole[1]


KILLED = """
import sys
from adsmc.studies.sweeps import Study, sweep
sweep(Study.default("PaperTwoDof", duration=0.1), 60, seed=2, out=sys.argv[1], workers=1, checkpoint=0.0, plot=False,
      progress=False)
"""


@pytest.fixture(scope="module")
def whole_of_sixty(tmp_path_factory) -> tuple:
    out = tmp_path_factory.mktemp("sixty") / "w.csv"
    sweep(Study.default("PaperTwoDof", duration=0.1), 60, seed=2, out=out, workers=1, progress=False, plot=False)
    return out.read_bytes(), (out.parent / "w.csv.json").read_bytes()


def resumed_once_free(out, samples):
    """Resume ``out`` as soon as the lock is free: a worker of the killed sweep holds it
    (a forked copy of its descriptor) until it sees its parent gone, within 0.2 s."""
    deadline = time.monotonic() + 30
    while True:
        try:
            return sweep(Study.default("PaperTwoDof", duration=0.1), samples, seed=2, out=out, workers=1, progress=False,
                         plot=False)
        except adsmc.OutputError as error:
            if "being written by another process" not in str(error) or time.monotonic() > deadline:
                raise
            time.sleep(0.05)


@pytest.mark.slow
@pytest.mark.parametrize("delay", [0.8, 1.2, 1.6, 2.0, 2.4, 2.8])
def test_a_sweep_sigkilled_at_any_moment_leaves_a_table_that_resumes(tmp_path, whole_of_sixty, delay):
    """SIGKILL while the table is checkpointed after every sample: whatever is left (no
    table, a table and the metadata of it or of the next) resumes to the whole table."""
    out = tmp_path / "s.csv"
    owner = subprocess.Popen([sys.executable, "-c", KILLED, str(out)])
    time.sleep(delay)
    owner.send_signal(signal.SIGKILL)
    owner.wait(30)
    left = fingerprint(out.read_bytes())["rows"] if out.exists() else None
    print(f"killed after {delay} s: {left} rows left")
    resumed = resumed_once_free(out, 60)
    assert out.read_bytes() == resumed.csv().encode() == whole_of_sixty[0]
    assert (tmp_path / "s.csv.json").read_bytes() == whole_of_sixty[1]


def held_rows_are_genuine(result) -> bool:
    """Every sample 0..2 has a row per controller with the parameters its seed draws."""
    by_sample = {}
    for row in result.rows:
        by_sample.setdefault(row["sample"], []).append(row["controller"])
    expected = {i: sample_parameters(STUDY, SEED, i) for i in range(SAMPLES)}
    return sorted(by_sample) == list(range(SAMPLES)) and all(
        sorted(c) == ["adsmc", "smc"] for c in by_sample.values()) and all(
        repr(row[name]) == repr(value) for row in result.rows for name, value in expected[row["sample"]].items())


def corrupt(data, original: bytes) -> bytes:
    """A random edit of ``original``: a cut, an insertion, a replaced span, a duplicated
    or dropped line."""
    kind = data.draw(st.sampled_from(["cut", "insert", "replace", "duplicate line", "drop line"]))
    at = data.draw(st.integers(0, len(original)))
    if kind == "cut":
        return original[:at] + original[at + data.draw(st.integers(1, 40)):]
    if kind in ("insert", "replace"):
        noise = data.draw(st.binary(min_size=1, max_size=12) | st.sampled_from([b",", b"\n", b'"', b"\r", b"\x00", b"nan",
                                                                                  b"1", b"[", b"{", b" "]))
        return original[:at] + noise + original[at + (len(noise) if kind == "replace" else 0):]
    rows = original.split(b"\n")
    line = data.draw(st.integers(0, len(rows) - 1))
    rows.insert(line, rows[line]) if kind == "duplicate line" else rows.pop(line)
    return b"\n".join(rows)


def refused_or_genuine(tmp_path, data: bytes, metadata: bytes):
    """Resuming either refuses in one line and leaves both files as they were, or holds
    only rows that are the study's own."""
    name = f"fuzz-{abs(hash((data, metadata)))}.csv"
    out, beside = tmp_path / name, tmp_path / (name + ".json")
    out.write_bytes(data)
    beside.write_bytes(metadata)
    try:
        result = sweep(STUDY, SAMPLES, SEED, out=out, workers=1, progress=False, plot=False)
    except adsmc.StudyError as error:
        assert str(error).startswith((f"{out}, line ", f"{out}: ", f"{beside}: ")) and "\n" not in str(error)
        assert out.read_bytes() == data and beside.read_bytes() == metadata
    else:
        assert held_rows_are_genuine(result)
    finally:
        for path in tmp_path.iterdir():
            path.unlink()


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.data())
def test_any_corruption_of_the_table_is_refused_or_yields_a_genuine_table(tmp_path, whole, data):
    refused_or_genuine(tmp_path, corrupt(data, whole[0]), whole[1])


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.data())
def test_any_corruption_of_the_metadata_is_refused_or_yields_a_genuine_table(tmp_path, whole, data):
    refused_or_genuine(tmp_path, whole[0], corrupt(data, whole[1]))


JSON = st.recursive(st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(max_size=8),
                    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4),
                    max_leaves=12)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(JSON)
def test_any_json_document_for_metadata_is_refused(tmp_path, whole, document):
    out, beside = tmp_path / "s.csv", tmp_path / "s.csv.json"
    out.write_bytes(whole[0])
    beside.write_text(json.dumps(document), encoding="utf-8")
    with pytest.raises(adsmc.StudyError) as caught:
        sweep(STUDY, SAMPLES, SEED, out=out, workers=1, progress=False, plot=False)
    assert str(caught.value).startswith(f"{beside}: ") and "\n" not in str(caught.value)
    assert out.read_bytes() == whole[0]


# -- one writer at a time ------------------------------------------------------------------


def test_a_second_writer_on_the_same_output_is_refused(tmp_path):
    out = tmp_path / "s.csv"
    with exclusive(out):
        with pytest.raises(adsmc.OutputError) as caught:
            sweep(STUDY, 1, out=out, workers=1, progress=False)
    assert str(caught.value) == (f"{out} is being written by another process (it holds {tmp_path / '.s.csv.lock'}); "
                                 "wait for it to finish or choose another output")
    assert not out.exists()
    sweep(STUDY, 1, out=out, workers=1, progress=False, plot=False)  # the lock went with its holder
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.csv", "s.csv.json", "s.parquet"]


WRITER = """
import sys
from adsmc.studies.sweeps import Study, sweep
sweep(Study.default("PaperTwoDof", duration=0.5), 12, out=sys.argv[1], workers=1, checkpoint=0.0, plot=False)
"""


@pytest.mark.slow
def test_two_sweeps_on_one_output_do_not_interleave(tmp_path):
    """A sweep running in another process holds the output: a second one is refused in
    one line and the first one's table comes out whole."""
    out = tmp_path / "s.csv"
    first = subprocess.Popen([sys.executable, "-c", WRITER, str(out)], stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while not (tmp_path / ".s.csv.lock").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    second = run_cli("sweep", "PaperTwoDof", "--samples", 12, "--duration", 0.5, "--out", out, "--workers", 1)
    assert second.returncode == 2 and second.stderr.count("\n") == 1
    assert "is being written by another process" in second.stderr
    assert first.wait(300) == 0
    whole = sweep(Study.default("PaperTwoDof", duration=0.5), 12, out=tmp_path / "whole.csv", workers=1, progress=False,
                  plot=False)
    assert out.read_text() == whole.csv()
    assert (tmp_path / "s.csv.json").read_bytes() == (tmp_path / "whole.csv.json").read_bytes()
    assert not (tmp_path / ".s.csv.lock").exists() and not os.path.exists(tmp_path / ".whole.csv.lock")
