"""Resuming a sweep trusts nothing in its table: every corruption is refused with one line
naming the file and the first bad line, the file is left byte for byte as it was, and
nothing else is written; a second writer on the same output is refused.

(Issue: a truncated last row, a garbage row, a dropped column or an unknown controller
ended in a traceback; a sample beyond --samples or a duplicated one was merged silently;
two sweeps on one output lost rows.)
"""

import os
import subprocess
import sys
import time

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import adsmc
from adsmc.io import exclusive
from adsmc.studies.sweeps import Study, sweep
from adsmc.studies.sweeps.sampling import sample_parameters

from conftest import run_cli

STUDY = Study.default("PaperTwoDof", duration=0.1)
SAMPLES, SEED = 3, 2


@pytest.fixture(scope="module")
def table(tmp_path_factory) -> bytes:
    """A whole table of 3 samples of two controllers: line 1 the study, line 2 the
    columns, lines 3-8 the rows (sample 0 adsmc, 0 smc, 1 adsmc, ...)."""
    out = tmp_path_factory.mktemp("whole") / "s.csv"
    sweep(STUDY, SAMPLES, SEED, out=out, workers=1, progress=False, plot=False)
    return out.read_bytes()


def lines(data: bytes) -> list:
    return data.decode().split("\n")


def edited(data: bytes, edit) -> bytes:
    rows = lines(data)
    edit(rows)
    return "\n".join(rows).encode()


def replace_field(rows, line, column, value):
    header = rows[1].split(",")
    fields = rows[line - 1].split(",")
    fields[header.index(column)] = value
    rows[line - 1] = ",".join(fields)


def drop_column(rows, column):
    index = rows[1].split(",").index(column)
    for i in range(1, len(rows) - 1):
        fields = rows[i].split(",")
        del fields[index]
        rows[i] = ",".join(fields)


CORRUPTIONS = {
    # name: (edit of the line list, the bad line, what the message says)
    "truncated last row": (lambda r: r.__setitem__(7, r[7][: len(r[7]) // 2]), 8, "expected 25 fields"),
    "garbage row": (lambda r: r.insert(8, "this is not a row"), 9, "expected 25 fields, got 1"),
    "dropped column": (lambda r: drop_column(r, "mse_base_yaw"), 2, "expected the columns"),
    "unknown controller": (lambda r: replace_field(r, 5, "controller", "pid"), 5,
                           "the controller must be one of adsmc, smc, got 'pid'"),
    "sample beyond --samples": (lambda r: [replace_field(r, n, "sample", "7") for n in (7, 8)], 7,
                                "the sample must be an integer in [0, 3) (--samples 3), got '7'"),
    "negative sample": (lambda r: replace_field(r, 3, "sample", "-1"), 3, "got '-1'"),
    "sample with a sign": (lambda r: replace_field(r, 3, "sample", "+0"), 3, "got '+0'"),
    "duplicated sample": (lambda r: r.insert(8, r[7]), 9, "sample 2 of smc is there twice (line 7 too)"),
    "incomplete sample": (lambda r: r.pop(4), 5, "sample 1 has rows for smc only"),
    "text in a metric": (lambda r: replace_field(r, 6, "rmse_elbow", "small"), 6, "column rmse_elbow must be a number, got 'small'"),
    "spaces in a metric": (lambda r: replace_field(r, 6, "rmse_elbow", " 0.1"), 6, "got ' 0.1'"),
    # spellings Python's float() and int() accept and the table never writes
    "other digits": (lambda r: replace_field(r, 6, "rmse_elbow", "\uff11"), 6, "got '\uff11'"),
    "upper-case exponent": (lambda r: replace_field(r, 6, "rmse_elbow", "1E5"), 6, "got '1E5'"),
    "Infinity": (lambda r: replace_field(r, 6, "settling_time_elbow", "-Infinity"), 6, "got '-Infinity'"),
    "overflowing": (lambda r: replace_field(r, 6, "rmse_elbow", "1e999"), 6, "got '1e999'"),
    "leading zero": (lambda r: replace_field(r, 3, "sample", "00"), 3, "got '00'"),
    # tables the sweep did not write itself
    "rows in another order": (lambda r: r.__setitem__(slice(2, 8), r[2:8][::-1]), 3,
                              "not written as a sweep writes its tables"),
    "a quoted field": (lambda r: r.__setitem__(4, '"1",' + r[4].split(",", 1)[1]), 5, "not written as a sweep writes"),
    "no last line break": (lambda r: r.pop(), 8, "not written as a sweep writes"),
    "a space in the header": (lambda r: r.__setitem__(1, r[1].replace(",", ", ", 1)), 2, "expected the columns"),
    "line ends of Windows": (lambda r: r.__setitem__(slice(0, None), [x + "\r" for x in r]), 1,
                             "a carriage return: a sweep ends its lines with \\n"),
    "a bool for the seed": (lambda r: r.__setitem__(0, r[0].replace('"seed": 2', '"seed": true')), 1,
                            "it holds another study or seed"),
    "a key twice in the provenance": (lambda r: r.__setitem__(0, r[0].replace('"seed": 2', '"seed": 5, "seed": 2')), 1,
                                      "it holds another study or seed"),
    "fabricated parameters": (lambda r: replace_field(r, 3, "a1", "1.0"), 3, "sample 0's a1 = 1.0 is not the"),
    "another seed": (lambda r: r.__setitem__(0, r[0].replace('"seed": 2', '"seed": 9')), 1, "it holds another study or seed"),
    "no provenance": (lambda r: r.pop(0), 1, "it holds another study or seed"),
    "unterminated quote": (lambda r: r.insert(8, '1,adsmc,"never closed'), 9, "not CSV: unexpected end of data"),
}


def assert_refused(tmp_path, data: bytes, line: int, fragment: str):
    out = tmp_path / "s.csv"
    out.write_bytes(data)
    with pytest.raises(adsmc.StudyError) as caught:
        sweep(STUDY, SAMPLES, SEED, out=out, workers=1, progress=False)
    message = str(caught.value)
    assert message.startswith(f"{out}, line {line}: ") and fragment in message and "\n" not in message, message
    assert message.endswith("the file is left as it is (choose another output, or remove it to start again)")
    assert out.read_bytes() == data
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.csv"]  # no figure, Parquet, lock or temporary


@pytest.mark.parametrize("name", list(CORRUPTIONS))
def test_a_corrupted_table_is_refused_naming_its_first_bad_line(tmp_path, table, name):
    edit, line, fragment = CORRUPTIONS[name]
    assert_refused(tmp_path, edited(table, edit), line, fragment)


@pytest.mark.parametrize("data, line, fragment", [
    (b"", 1, "it holds another study or seed"),
    (b"\xff\xfe# adsmc sweep", 1, "not UTF-8 text"),
    (None, 5, "not UTF-8 text"),  # a bad byte in line 5 of the real table
    (None, 4, "a NUL byte, which no table holds"),
])
def test_bytes_that_are_not_a_text_table_are_refused(tmp_path, table, data, line, fragment):
    if data is None:
        rows = table.split(b"\n")
        rows[line - 1] = rows[line - 1][:10] + (b"\xc3\x28" if "UTF-8" in fragment else b"\x00") + rows[line - 1][10:]
        data = b"\n".join(rows)
    assert_refused(tmp_path, data, line, fragment)


def test_the_command_line_refuses_a_corrupted_table_in_one_line(tmp_path, table):
    out = tmp_path / "s.csv"
    data = edited(table, CORRUPTIONS["duplicated sample"][0])
    out.write_bytes(data)
    result = run_cli("sweep", "PaperTwoDof", "--samples", 3, "--seed", 2, "--duration", 0.1, "--out", out, "--workers", 1)
    assert result.returncode == 2 and result.stderr.count("\n") == 1
    assert result.stderr.startswith(f"adsmc: error: {out}, line 9: sample 2 of smc is there twice")
    assert out.read_bytes() == data


def test_a_whole_table_resumes_unchanged(tmp_path, table):
    out = tmp_path / "s.csv"
    out.write_bytes(table)
    result = sweep(STUDY, SAMPLES, SEED, out=out, workers=1, progress=False, plot=False)
    assert out.read_bytes() == table and result.csv().encode() == table


def held_rows_are_genuine(result) -> bool:
    """Every sample 0..2 has a row per controller with the parameters its seed draws."""
    by_sample = {}
    for row in result.rows:
        by_sample.setdefault(row["sample"], []).append(row["controller"])
    expected = {i: sample_parameters(STUDY, SEED, i) for i in range(SAMPLES)}
    return sorted(by_sample) == list(range(SAMPLES)) and all(
        sorted(c) == ["adsmc", "smc"] for c in by_sample.values()) and all(
        repr(row[name]) == repr(value) for row in result.rows for name, value in expected[row["sample"]].items())


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.data())
def test_any_corruption_is_refused_or_yields_a_genuine_table(tmp_path, table, data):
    """Random edits of the bytes (a cut, an insertion, a replaced span, a duplicated or
    dropped line): the resume either refuses with one line and leaves the file as it
    was, or holds only rows that are the study's own."""
    kind = data.draw(st.sampled_from(["cut", "insert", "replace", "duplicate line", "drop line"]))
    at = data.draw(st.integers(0, len(table)))
    corrupted = table
    if kind == "cut":
        corrupted = table[:at] + table[at + data.draw(st.integers(1, 40)):]
    elif kind in ("insert", "replace"):
        noise = data.draw(st.binary(min_size=1, max_size=12) | st.sampled_from([b",", b"\n", b'"', b"\r", b"\x00", b"nan"]))
        corrupted = table[:at] + noise + table[at + (len(noise) if kind == "replace" else 0):]
    else:
        rows = table.split(b"\n")
        line = data.draw(st.integers(0, len(rows) - 1))
        rows.insert(line, rows[line]) if kind == "duplicate line" else rows.pop(line)
        corrupted = b"\n".join(rows)
    out = tmp_path / f"fuzz-{abs(hash(corrupted))}.csv"
    out.write_bytes(corrupted)
    try:
        result = sweep(STUDY, SAMPLES, SEED, out=out, workers=1, progress=False, plot=False)
    except adsmc.StudyError as error:
        assert str(error).startswith(f"{out}, line ") and "\n" not in str(error)
        assert out.read_bytes() == corrupted
    else:
        assert held_rows_are_genuine(result)
    finally:
        out.unlink()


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
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.csv", "s.parquet"]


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
    assert not (tmp_path / ".s.csv.lock").exists() and not os.path.exists(tmp_path / ".whole.csv.lock")
