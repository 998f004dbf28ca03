"""Workflow steps' process settings and logging: the environment every job runs with
(:data:`JOB_ENV`), and :func:`logged`, which sends a step's log records and warnings to its log file."""

from __future__ import annotations

import contextlib
import logging
import os
import sys
import time
from pathlib import Path
from typing import Iterator

__all__ = ["logged", "JOB_ENV", "job_environ", "timing_job"]

#: Environment of every workflow job (set by workflow/Snakefile; the large benchmark's worker gets it too):
#: * one BLAS thread: Snakemake already runs jobs side by side on the cores, and oversubscribed BLAS
#:   threads make the small dense solves of the channel fits 10-30x slower;
#: * glibc malloc: arrays up to 32 MiB from the heap, and freed memory kept there (no trim).  By default
#:   each large temporary (an 800 x 800 matrix is 5 MB) is a fresh mmap whose pages fault in one by one,
#:   ~2 µs each on this kind of machine: 1,250 faults, 2.5 ms, for a 2.5 MB array, more than computing
#:   it.  It applies to every method timed in a job alike (gstools runs in the same process).
JOB_ENV = {
    "OPENBLAS_NUM_THREADS": "1",
    "OMP_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "MALLOC_MMAP_THRESHOLD_": "33554432",
    "MALLOC_TRIM_THRESHOLD_": "1073741824",
}

#: the thread variables Snakemake sets to a job's ``threads`` for its scripts
_THREAD_VARS = ("OMP_NUM_THREADS", "GOTO_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS")


def job_environ(env) -> dict:
    """``env`` (a mapping, e.g. os.environ) with :data:`JOB_ENV` applied for a timed process: every
    BLAS / OpenMP thread variable 1, the malloc settings unless ``env`` already sets them."""
    out = dict(env)
    for var, val in JOB_ENV.items():
        out.setdefault(var, val)
    for var in _THREAD_VARS:
        out[var] = "1"
    return out


def timing_job() -> None:
    """First call of a workflow script that times methods against each other.  Such a job takes all
    the cores (``threads: TIMING_THREADS``, workflow/rules/common.smk) so that no other job runs beside
    its timings; Snakemake then sets the BLAS/OpenMP thread variables to that count, and this puts
    them back to one thread (the timing protocol: one BLAS thread, both methods alike) with the rest
    of :data:`JOB_ENV` (:func:`job_environ`).  Must run before numpy is imported (BLAS reads them
    when it loads)."""
    if "numpy" in sys.modules:
        raise RuntimeError("timing_job() must be called before numpy is imported (BLAS reads its thread count on load)")
    os.environ.update(job_environ(os.environ))


@contextlib.contextmanager
def logged(log_path: str | os.PathLike, level: int = logging.INFO) -> Iterator[logging.Logger]:
    """Route ``logging`` (and Python warnings) to ``log_path`` for the duration of a step.

    The log gets a start and an end line with the elapsed time; an exception is
    logged with its traceback and re-raised, so Snakemake marks the job failed
    and removes its outputs.
    """
    path = Path(log_path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handler = logging.FileHandler(path, mode="w", encoding="utf-8")
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    stream = logging.StreamHandler(sys.stderr)
    stream.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s"))
    stream.setLevel(logging.WARNING)
    root = logging.getLogger()
    old_level = root.level
    root.addHandler(handler)
    root.addHandler(stream)
    root.setLevel(level)
    logging.captureWarnings(True)
    log = logging.getLogger("commaware.step")
    start = time.perf_counter()
    log.info("start")
    try:
        yield log
    except BaseException:
        log.exception("failed after %.2f s", time.perf_counter() - start)
        raise
    else:
        log.info("done in %.2f s", time.perf_counter() - start)
    finally:
        logging.captureWarnings(False)
        root.removeHandler(handler)
        root.removeHandler(stream)
        root.setLevel(old_level)
        handler.close()
