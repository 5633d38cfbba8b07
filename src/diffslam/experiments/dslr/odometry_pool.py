"""Many odometry sequences at once: each in one of `workers` processes (`diffslam.workers.pinned_workers`).

Why: one sequence runs on the pin's one thread (the same poses on every machine), so a stage that registers some
sixty sequences one after the other would leave the other cores idle. A worker runs exactly what the odometry
function runs in the caller (a fresh odometry per sequence, the same threads), so the poses do not depend on the
number of workers. With one worker the sequences run in the caller, no process started.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor

import numpy as np
from tqdm import tqdm

from diffslam.errors import DataError

Odometry = Callable[..., np.ndarray]
"""`odometry(scans, params, desc, progress) -> (T, 4, 4) poses`: a module-level function (the worker processes
import it), e.g. `frame_icp.frame_icp_poses` or `kiss_icp.kiss_icp_poses`."""


class OdometryPool:
    """Use as a context manager; `submit` returns a future of the (T, 4, 4) poses, a bar counts finished
    sequences."""

    def __init__(self, workers: int, desc: str = "odometry sequences") -> None:
        self.bar = tqdm(desc=desc, unit="sequence", total=0)
        self.executor = (ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))
                         if workers > 1 else None)

    def submit(self, odometry: Odometry, scans: np.ndarray, params, desc: str) -> Future:
        """Start `odometry` on `scans` ((T, ..., 3) xyz metres) with its `params`; its `DataError`, if any, is
        raised by `result()`."""
        self.bar.total += 1
        self.bar.refresh()
        if self.executor is None:
            future: Future = Future()
            try:
                future.set_result(odometry(scans, params, desc))
            except DataError as err:
                future.set_exception(err)
        else:
            future = self.executor.submit(odometry, scans, params, desc, False)
        future.add_done_callback(lambda _: self.bar.update())
        return future

    def __enter__(self) -> OdometryPool:
        return self

    def __exit__(self, *exc) -> None:
        if self.executor is not None:
            self.executor.shutdown(wait=exc[0] is None, cancel_futures=exc[0] is not None)
        self.bar.close()
