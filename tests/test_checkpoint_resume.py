"""Long runs survive (issue 7): a run killed with SIGKILL between checkpoints and rerun with the
same command ends with exactly the arrays of an uninterrupted run; a changed config is refused
with the differing keys named; a kill never leaves a file under the output's name."""

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr
import yaml

from conftest import tiny_bed_config


def config_file(tmp_path, **run):
    # ~1.5 s of stepping after start-up at ~2000 steps/s (2026-12-17): the kill lands between
    # the first and the second checkpoint with time to spare
    cfg = tiny_bed_config(duration=0.45, averaging_start=0.15, sample_interval=0.0075,
                          snapshot_times=[0.15, 0.45], checkpoint_interval=0.5, **run)
    path = tmp_path / "bed.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def fluidbed(*args, **kwargs):
    return [sys.executable, "-m", "solver", *args]


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("whole")
    out = tmp / "bed.nc"
    proc = subprocess.run(fluidbed("run", str(config_file(tmp)), "--out", str(out), "-q"),
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr
    return out


def test_sigkill_then_rerun_gives_the_uninterrupted_result(tmp_path, uninterrupted):
    config = config_file(tmp_path)
    out = tmp_path / "bed.nc"
    checkpoint = tmp_path / "bed.nc.checkpoint.npz"
    proc = subprocess.Popen(fluidbed("run", str(config), "--out", str(out), "-q"),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 600
    while not checkpoint.exists() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    assert checkpoint.exists(), "no checkpoint appeared before the run ended"
    time.sleep(0.25)  # past the first checkpoint, between two of them
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not out.exists(), "a killed run left a file under the output's name"
    resumed = subprocess.run(fluidbed("run", str(config), "--out", str(out)),
                             capture_output=True, text=True, timeout=900)
    assert resumed.returncode == 0, resumed.stderr
    assert "resumed from" in resumed.stderr
    assert not checkpoint.exists(), "the checkpoint of a finished run is removed"
    a, b = xr.open_dataset(uninterrupted), xr.open_dataset(out)
    for name in a.data_vars:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)
    a.close()
    b.close()


def test_a_kept_final_checkpoint_rewrites_a_deleted_result_without_stepping(tmp_path,
                                                                            uninterrupted):
    """--keep-checkpoint (the workflow's): Snakemake deletes a finished run file it did not see
    finish; the rerun rewrites it from the finished state, identical to the first."""
    config = config_file(tmp_path)
    out = tmp_path / "bed.nc"
    checkpoint = tmp_path / "bed.nc.checkpoint.npz"
    first = subprocess.run(fluidbed("run", str(config), "--out", str(out), "--keep-checkpoint"),
                           capture_output=True, text=True, timeout=900)
    assert first.returncode == 0, first.stderr
    assert checkpoint.exists()
    out.unlink()
    again = subprocess.run(fluidbed("run", str(config), "--out", str(out), "--keep-checkpoint"),
                           capture_output=True, text=True, timeout=900)
    assert again.returncode == 0, again.stderr
    total = int(round(0.45 / 150e-6))
    assert f"at step {total}" in again.stderr and "checkpoint written" not in again.stderr
    a, b = xr.open_dataset(uninterrupted), xr.open_dataset(out)
    for name in a.data_vars:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)
    a.close()
    b.close()


def test_sigterm_writes_a_checkpoint_and_a_changed_config_is_refused(tmp_path):
    config = config_file(tmp_path)
    out = tmp_path / "bed.nc"
    checkpoint = tmp_path / "bed.nc.checkpoint.npz"
    proc = subprocess.Popen(fluidbed("run", str(config), "--out", str(out), "-q"),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 600
    while not checkpoint.exists() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "resume" in err
    assert checkpoint.exists() and not out.exists()
    changed = subprocess.run(
        fluidbed("run", str(config), "--out", str(out), "--set", "particles.friction=0.2",
                 "--set", "inlet.superficial_velocity=0.12"),
        capture_output=True, text=True, timeout=300)
    assert changed.returncode == 2, changed.stderr
    line = changed.stderr.strip().splitlines()[-1]
    assert "particles.friction" in line and "inlet.superficial_velocity" in line
    assert "--restart" in line


def test_checkpoint_of_the_terminated_history_format_loads_with_its_contacts():
    """Checkpoints written before 2026-12-17 end each history row at the first -1 and hold three
    per-bead contact diagnostics the kernel no longer keeps: they load with the same contacts."""
    from solver.config import load_config
    from solver.simulation import FluidizedBed

    params = load_config(tiny_bed_config()).lattice()
    bed = FluidizedBed(params)
    for _ in range(300):  # the beads have settled into contacts with springs
        bed.step()
    st = bed.particles
    assert len(st.contacts()) > 30
    old = _fixed_slot_history({k: np.array(v, copy=True) for k, v in bed.state_arrays().items()})
    rows, used = old["particle_contact_partner"], old.pop("particle_contact_history_count")
    rows[np.arange(rows.shape[1]) >= used[:, None]] = -1
    # the second history buffer and the per-bead diagnostics of that format
    old["particle__partner_scratch"] = rows.copy()
    old["particle__spring_scratch"] = old["particle_contact_spring"].copy()
    for name in ("_max_overlap", "_slot_overflow", "_contact_count"):
        old[f"particle_{name}"] = np.zeros(st.n)
    resumed = FluidizedBed(params)
    resumed.load_state_arrays(old)
    assert np.array_equal(resumed.particles.contact_history_count, st.contact_history_count)
    assert resumed.particles.contacts() == st.contacts()
    bed.step()
    resumed.step()
    assert np.array_equal(resumed.particles.position, bed.particles.position)


def test_checkpoint_with_every_pair_twice_loads_with_each_pair_once():
    """Checkpoints written before 2026-12-17 (second session) hold each pair of beads twice, in
    both beads' neighbour lists and history rows with exactly negated springs: they load with
    each pair once, in the row of its lower index, and resume bit-identically."""
    from solver.config import load_config
    from solver.simulation import FluidizedBed

    params = load_config(tiny_bed_config()).lattice()
    bed = FluidizedBed(params)
    for _ in range(300):
        bed.step()
    st = bed.particles
    pairs = [(i, q) for i, q in st.contacts() if q >= 0]
    assert len(pairs) > 15
    old = _fixed_slot_history({k: np.array(v, copy=True) for k, v in bed.state_arrays().items()
                               if not k.startswith("particle_reverse_")})
    partner, spring = old["particle_contact_partner"], old["particle_contact_spring"]
    count = old["particle_contact_history_count"]
    for i in range(st.n):  # the partner's copy of every pair, spring negated
        for q, xi in zip(*st.contact_history(i)):
            if q >= 0:
                partner[q, count[q]] = i
                spring[q, count[q]] = -xi
                count[q] += 1
    rows = [list(st.neighbours[st.neighbour_offsets[i]:st.neighbour_offsets[i + 1]])
            for i in range(st.n)]
    for i in range(st.n):
        for j in list(rows[i]):
            if j > i:
                rows[j].insert(0, i)  # the lower partners first: dropped, whatever the order
    old["particle_neighbour_offsets"] = np.cumsum([0] + [len(r) for r in rows])
    old["particle_neighbours"] = np.array(sum(rows, []), dtype=np.int64)
    assert len(old["particle_neighbours"]) == 2 * len(st.neighbours)
    resumed = FluidizedBed(params)
    resumed.load_state_arrays(old)
    rs = resumed.particles
    assert rs.contacts() == st.contacts()
    assert np.array_equal(rs.contact_history_count, st.contact_history_count)
    for i in range(st.n):
        assert all(np.array_equal(a, b) for a, b in zip(rs.contact_history(i), st.contact_history(i)))
    assert np.array_equal(rs.neighbours, st.neighbours)
    assert np.array_equal(rs.reverse_entries, st.reverse_entries)
    for _ in range(5):
        bed.step()
        resumed.step()
    assert np.array_equal(resumed.particles.position, bed.particles.position)
    assert np.array_equal(resumed.fluid.velocity, bed.fluid.velocity)


def test_checkpoint_holding_the_populations_themselves_loads():
    """Checkpoints written before 2026-12-17 (fifth session) hold f, not the stored f - w rho_0:
    they load to the same state up to the round-off of the shift, and resume."""
    from solver.config import load_config
    from solver.simulation import FluidizedBed

    params = load_config(tiny_bed_config()).lattice()
    bed = FluidizedBed(params)
    for _ in range(50):
        bed.step()
    old = {k: np.array(v, copy=True) for k, v in bed.state_arrays().items()}
    old.pop("fluid_f_deviation")
    old["fluid_f"] = np.array(bed.fluid.populations)
    resumed = FluidizedBed(params)
    resumed.load_state_arrays(old)
    deviation = bed.fluid.population_deviation
    assert np.abs(resumed.fluid.population_deviation - deviation).max() < 1e-14 * 8
    assert np.abs(deviation).max() > 1e-6  # the flow is in the state, not only the rest
    for _ in range(5):
        bed.step()
        resumed.step()
    assert np.abs(resumed.fluid.velocity - bed.fluid.velocity).max() < 1e-12


def _fixed_slot_history(arrays):
    """State arrays with the contact history in 16 fixed slots per bead, the format of
    checkpoints written before 2026-12-17 (third session), instead of compact."""
    from solver.contacts import history_slots

    start = arrays.pop("particle_history_start")
    count = arrays["particle_contact_history_count"]
    arrays["particle_contact_partner"], arrays["particle_contact_spring"] = history_slots(
        start, count, arrays["particle_contact_partner"], arrays["particle_contact_spring"], 16)
    return arrays


def test_a_result_write_that_fails_for_any_reason_keeps_the_finished_state(tmp_path,
                                                                          monkeypatch):
    """Not only a full disk: whatever breaks the result's writing, the finished state is
    checkpointed, and the rerun writes the result from it without stepping."""
    from solver import checkpoint, io, simulation

    cfg = tiny_bed_config()
    out = tmp_path / "bed.nc"

    def broken(ds, path, complevel=4):
        raise ValueError("a library refused the dataset")

    monkeypatch.setattr(io, "write_dataset_atomic", broken)
    with pytest.raises(ValueError, match="refused"):
        simulation.run(cfg, out=out, threads=1)
    assert not out.exists()
    kept = checkpoint.load(checkpoint.checkpoint_path(out))
    total = int(kept["bed_step_index"])
    assert total == round(0.06 / 150e-6)
    monkeypatch.undo()
    expected = simulation.run(cfg, threads=1)
    again = simulation.run(cfg, out=out, threads=1)
    for name in expected.data_vars:
        np.testing.assert_array_equal(again[name].values, expected[name].values, err_msg=name)
    assert not checkpoint.checkpoint_path(out).exists()
