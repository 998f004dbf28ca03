"""Logging for workflow steps: send a step's log records and warnings to its log file."""

from __future__ import annotations

import contextlib
import logging
import os
import sys
import time
from pathlib import Path
from typing import Iterator

__all__ = ["logged"]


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
