"""A declared background load, for timing the method comparison on a busy machine.

``ch2.faster_than_gstools`` has to survive "a machine that is running other jobs".  Which other jobs a
user's machine runs is unknown; this module runs a fixed, reproducible stand-in: ``processes``
separate processes (one BLAS thread each), each looping until stopped over the two kinds of work a
numerical job does,

* a product of two ``matrix_n`` x ``matrix_n`` float64 matrices (compute-bound, and it replaces the
  shared cache's contents), then
* a copy of a ``copy_mb`` MB array (memory-bandwidth-bound).

With as many load processes as cores, the timed process shares every core with a load process: the
scheduler splits the cores' time between them, and the two compete for cache and memory bandwidth.
The load changes timings only: every result a timed job writes is computed exactly as without it.

Use::

    with BackgroundLoad(processes=2):
        rows = run_link_comparison(...)
"""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys

from ..runlog import job_environ

__all__ = ["BackgroundLoad", "LOAD_MATRIX_N", "LOAD_COPY_MB"]

#: matrix size of the compute part of a load process's loop (a 1000 x 1000 product: ~0.1 s on one core)
LOAD_MATRIX_N = 1000
#: size (MB) of the array the memory part of the loop copies
LOAD_COPY_MB = 128

#: how long (s) to wait for a load process to start or to stop before giving up
_START_TIMEOUT_S = 60.0
_STOP_TIMEOUT_S = 30.0
#: what a load process prints once its arrays are allocated and its loop begins
_READY = "ready"


def _load_loop(matrix_n: int, copy_mb: int) -> None:  # pragma: no cover - runs in a load process
    import numpy as np

    rng = np.random.default_rng(0)
    a = rng.standard_normal((matrix_n, matrix_n))
    b = rng.standard_normal((matrix_n, matrix_n))
    src = np.ones(copy_mb * 2**20 // 8)
    dst = np.empty_like(src)
    print(_READY, flush=True)
    while True:  # until terminated
        a @ b
        np.copyto(dst, src)


@dataclasses.dataclass
class BackgroundLoad:
    """Context manager running ``processes`` load processes (see the module) while its block runs.

    ``processes = 0`` runs none (the block runs on a quiet machine).  Each is a separate interpreter
    (``python -m commaware.channel.background_load``) with one BLAS thread; they have allocated their
    arrays before the block begins and are terminated when it ends, also when it raises.  A load
    process that ended before the block did is an error (the block did not run under the declared load).
    """

    processes: int
    matrix_n: int = LOAD_MATRIX_N
    copy_mb: int = LOAD_COPY_MB

    def __post_init__(self):
        for name in ("processes", "matrix_n", "copy_mb"):
            v = getattr(self, name)
            low = 0 if name == "processes" else 1
            if not (isinstance(v, int) and not isinstance(v, bool) and v >= low):
                raise ValueError(f"BackgroundLoad.{name}: must be an integer >= {low}, got {v!r}")
        self._procs: list[subprocess.Popen] = []

    def __enter__(self) -> "BackgroundLoad":
        env = job_environ(os.environ)  # one BLAS thread, as every timed workflow process
        cmd = [sys.executable, "-m", __name__, str(self.matrix_n), str(self.copy_mb)]
        try:
            for _ in range(self.processes):
                self._procs.append(subprocess.Popen(cmd, env=env, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                                    stderr=subprocess.PIPE, text=True))
            for p in self._procs:
                line = _read_line(p, _START_TIMEOUT_S)
                if line != _READY:
                    err = p.stderr.read() if p.poll() is not None else ""
                    raise RuntimeError(f"BackgroundLoad: a load process did not start within {_START_TIMEOUT_S:.0f} s "
                                       f"(exit code {p.poll()}): {err.strip()[-500:] or line!r}")
        except BaseException:
            self._shutdown()
            raise
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        died = [p.returncode for p in self._procs if p.poll() is not None]
        self._shutdown()
        if died and exc_type is None:
            raise RuntimeError(f"BackgroundLoad: {len(died)} of {self.processes} load processes ended before the "
                               f"block did (exit codes {died}): the block did not run under the declared load")

    def alive(self) -> int:
        """How many load processes are running."""
        return sum(p.poll() is None for p in self._procs)

    def _shutdown(self) -> None:
        for p in self._procs:
            if p.poll() is None:
                p.terminate()
        for p in self._procs:
            try:
                p.wait(_STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
            for stream in (p.stdout, p.stderr):
                stream.close()
        self._procs = []


def _read_line(p: subprocess.Popen, timeout_s: float) -> str:
    """The first line ``p`` prints, "" if it prints none within ``timeout_s`` (or exits)."""
    import selectors

    with selectors.DefaultSelector() as sel:
        sel.register(p.stdout, selectors.EVENT_READ)
        if not sel.select(timeout_s):
            return ""
    return p.stdout.readline().strip()


if __name__ == "__main__":  # pragma: no cover - a load process
    _load_loop(int(sys.argv[1]), int(sys.argv[2]))
