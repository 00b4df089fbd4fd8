import os

import pytest

from warehouse_marl.train.results import (
    CsvLog,
    ResultsError,
    atomic_write_text,
    check_writable,
)


def test_csv_truncates_back_to_the_checkpointed_length(tmp_path):
    log = CsvLog(tmp_path / "e.csv", ("a", "b"))
    log.open(None)
    log.write_rows([(1, 2.5)])
    mark = log.tell()
    log.write_rows([(2, None), (3, 4)])  # written after the checkpoint: must go on resume
    log.close()
    log.open(mark)
    log.write_rows([(2, 9)])
    log.close()
    assert (tmp_path / "e.csv").read_text() == "a,b\n1,2.5\n2,9\n"


def test_csv_shorter_than_checkpoint_is_an_error(tmp_path):
    log = CsvLog(tmp_path / "e.csv", ("a",))
    log.open(None)
    log.close()
    with pytest.raises(ResultsError, match="shorter"):
        log.open(10_000)


def test_atomic_write_leaves_no_temporary_files(tmp_path):
    atomic_write_text(tmp_path / "x.txt", "one")
    atomic_write_text(tmp_path / "x.txt", "two")
    assert (tmp_path / "x.txt").read_text() == "two"
    assert os.listdir(tmp_path) == ["x.txt"]


def test_results_dir_under_a_file_is_a_one_line_error(tmp_path):
    f = tmp_path / "file"
    f.write_text("")
    with pytest.raises(ResultsError, match="not writable"):
        check_writable(f / "run")
