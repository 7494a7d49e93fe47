"""Result files carry a checksum of their content, and the summary refuses a damaged one with
one line naming the file (issue 24): cut short, flipped bytes, values changed behind the
checksum, or no checksum at all."""

import netCDF4
import numpy as np
import pytest

from solver.analysis import summarize_runs, synthetic_run
from solver.errors import DamagedFileError
from solver.io import open_result, verify_result_file, write_dataset_atomic


@pytest.fixture
def run_file(tmp_path):
    path = tmp_path / "U15.25.nc"
    write_dataset_atomic(synthetic_run(0.1525, seed=1), path)
    return path


def refused(path, match):
    with pytest.raises(DamagedFileError, match=match) as info:
        summarize_runs([path])
    assert str(path) in str(info.value) and "\n" not in str(info.value)


def test_an_intact_result_file_passes_and_reads_back_its_values(run_file):
    verify_result_file(run_file)
    expected = synthetic_run(0.1525, seed=1)
    back = open_result(run_file)
    for name in expected.data_vars:
        np.testing.assert_array_equal(back[name].values, expected[name].values, err_msg=name)
    assert summarize_runs([run_file]).sizes["superficial_velocity"] == 1


def test_a_truncated_result_file_is_refused(run_file):
    data = run_file.read_bytes()
    run_file.write_bytes(data[: len(data) * 2 // 3])
    refused(run_file, "cannot be read|checksum")


@pytest.mark.parametrize("where", [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9])
def test_flipped_bytes_are_refused_or_change_nothing_a_reader_sees(run_file, where):
    """64 flipped bytes at a tenth of the file's length apart: each case is refused, or fell in
    space the file does not use (HDF5 leaves some) and every value reads back as written."""
    expected = open_result(run_file)
    data = bytearray(run_file.read_bytes())
    start = int(len(data) * where)
    data[start:start + 64] = bytes(b ^ 0xFF for b in data[start:start + 64])
    run_file.write_bytes(bytes(data))
    try:
        summary = summarize_runs([run_file])
    except DamagedFileError as exc:
        assert str(run_file) in str(exc) and "\n" not in str(exc)
        return
    back = open_result(run_file)
    for name in expected.variables:
        np.testing.assert_array_equal(back[name].values, expected[name].values, err_msg=name)
    assert back.attrs == expected.attrs
    assert summary.sizes["superficial_velocity"] == 1


def test_a_value_changed_behind_the_checksum_is_refused(run_file):
    with netCDF4.Dataset(run_file, "a") as nc:
        nc.variables["bed_mean_solids_fraction"][...] = 0.5
    refused(run_file, "does not match its checksum")


def test_a_file_without_a_checksum_is_refused(tmp_path):
    path = tmp_path / "plain.nc"
    synthetic_run(0.1525).to_netcdf(path)
    refused(path, "no content_sha256")
