"""The declared background load of the busy-machine rerun (commaware.channel.background_load)."""

import os
import signal

import pytest

from commaware.channel.background_load import BackgroundLoad

SMALL = dict(matrix_n=40, copy_mb=1)  # a light load: the test checks the processes, not their weight


def test_no_processes_is_a_quiet_block():
    with BackgroundLoad(0) as load:
        assert load.alive() == 0


def test_processes_run_during_the_block_and_are_gone_after_it():
    with BackgroundLoad(2, **SMALL) as load:
        assert load.alive() == 2
        pids = [p.pid for p in load._procs]
    assert load.alive() == 0
    for pid in pids:
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)  # reaped, not a zombie of this process


def test_an_error_in_the_block_stops_the_load_and_propagates():
    load = BackgroundLoad(1, **SMALL)
    with pytest.raises(KeyError, match="inside"):
        with load:
            raise KeyError("inside")
    assert load.alive() == 0


def test_a_load_process_that_dies_during_the_block_is_an_error():
    with pytest.raises(RuntimeError, match="1 of 2 load processes ended before the block"):
        with BackgroundLoad(2, **SMALL) as load:
            p = load._procs[0]
            os.kill(p.pid, signal.SIGKILL)
            p.wait()


@pytest.mark.parametrize("name, kw", [("processes", dict(processes=-1)), ("processes", dict(processes=1.5)),
                                      ("processes", dict(processes=True)), ("matrix_n", dict(processes=1, matrix_n=0)),
                                      ("copy_mb", dict(processes=1, copy_mb="8"))])
def test_bad_settings_are_refused_by_name(name, kw):
    with pytest.raises(ValueError, match=f"BackgroundLoad.{name}"):
        BackgroundLoad(**kw)
