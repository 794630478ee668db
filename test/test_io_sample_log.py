"""The sim's lossless sample log: bit-exact round trip, streaming, a cut-short file."""

from __future__ import annotations

import numpy as np
import pytest
from rosbags.highlevel import AnyReader

from conftest import params
from trum_ros.io.sample_log import SampleLogWriter, read_samples, sample_columns, trajectory_rows
from trum_ros.model.api import DriveCommand
from trum_ros.model.resolved import ResolvedStepper


@pytest.fixture(scope="module")
def chunks():
    stepper = ResolvedStepper(params("hdd_pull_spring", "contact.nodes_per_tooth=2", "contact.nodes_radial=1"))
    out = [stepper.advance(1e-3) for _ in range(3)]
    stepper.set_drive(DriveCommand(40.0, 50.0, -1.0, 119e3))  # another time step
    return out + [stepper.advance(2e-3) for _ in range(2)]


def test_round_trip_is_bit_exact(tmp_path, chunks):
    path = tmp_path / "samples.mcap"
    with SampleLogWriter(path, metadata={"model": "resolved"}) as log:
        for chunk in chunks:
            log.append(chunk)
    back = read_samples(path)
    rows = np.concatenate([trajectory_rows(chunk) for chunk in chunks])
    assert trajectory_rows(back).view(np.uint64).tolist() == rows.view(np.uint64).tolist()
    assert len(sample_columns()) == rows.shape[1] and sample_columns()[0] == "t_s"
    with AnyReader([path]) as reader:
        (connection,) = [c for c in reader.connections if c.topic == "/trum/samples"]
        assert connection.msgtype == "std_msgs/msg/Float64MultiArray"
        msg = reader.deserialize(next(reader.messages([connection]))[2], connection.msgtype)
        assert msg.layout.dim[1].label == ",".join(sample_columns())


def test_cut_short_log_reads_to_its_last_chunk(tmp_path, chunks):
    """A killed writer leaves the chunks written so far readable: a prefix of the samples."""
    path = tmp_path / "killed.mcap"
    log = SampleLogWriter(path, compression="none")
    for chunk in chunks:
        log.append(chunk)
    log.append(chunks[0].window(0.0, 2e-4))  # stays in the chunk in progress
    log._log._file.flush()  # the completed chunks, not the one in progress (as a kill leaves it)
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(path.read_bytes())
    log.close()
    back = trajectory_rows(read_samples(cut))
    rows = np.concatenate([trajectory_rows(chunk) for chunk in chunks])
    assert 0 < len(back) < len(rows) + 1
    assert back.view(np.uint64).tolist() == rows[:len(back)].view(np.uint64).tolist()
