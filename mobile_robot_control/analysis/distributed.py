# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Plant studies split into batches, run in-process or on a Dask cluster (``montecarlo``, ``tune``).

Every plant is drawn up front from the seed (:func:`.montecarlo.draw_plants`); a study
hands the whole :class:`~..core.batch.PlantBatch` to :meth:`BatchRunner.simulate`, which cuts
it into consecutive batches of ``batch_size`` plants (:func:`split`: the same cut for the
same ``n`` and ``batch_size``, whoever runs it), runs
:func:`~..core.batch.simulate_batch` on each, and joins the results in the plants' order.
Each robot of a batch is computed by element-wise numpy operations of its own, so that the
numbers do not depend on where a batch runs: in this process (``workers=0``), on a
``distributed.LocalCluster`` of ``workers`` processes with one thread each (the default: one
per core; the batch's compiled loop, which shares the robots among every core in this
process, is given one thread in each worker), or on a running scheduler given by address
(``tcp://host:8786``), whose workers must have this package installed. A line on stderr
reports each finished batch.

``dask.distributed`` is imported here only, when a cluster is asked for; the core never
imports it.
"""

import logging
import os
import re
import sys
import time

import numpy as np

from ..core.batch import BatchResult, PlantBatch, simulate_batch

DEFAULT_BATCH_SIZE = 1000
CONNECT_TIMEOUT_S = 5.0
_ADDRESS = re.compile(r'(tcp|tls|inproc|ws|wss|ucx)://[^\s:/]+(:\d+)?\Z')


class ClusterError(Exception):
    """A scheduler that cannot be reached or a cluster that cannot start (one line, exit 2)."""


def default_workers():
    """Return one worker per core (``os.cpu_count()``)."""
    return os.cpu_count() or 1


def split(n, batch_size):
    """
    Return the ``slice`` of each batch: consecutive, ``batch_size`` plants each, the last one less.

    >>> split(5, 2)
    [slice(0, 2, None), slice(2, 4, None), slice(4, 5, None)]
    """
    if batch_size < 1:
        raise ValueError(f'batch size must be >= 1, got {batch_size}')
    return [slice(i, min(i + batch_size, n)) for i in range(0, n, batch_size)]


def run_one(scenario, duration_s, base, arrays, controller, motor_limit=None):
    """Run :func:`simulate_batch` on one batch (a worker's task); return its result."""
    n = len(arrays['mass'])
    return simulate_batch(scenario, duration_s, PlantBatch(base, n, overrides=arrays),
                          controller=controller, motor_limit=motor_limit)


def join(parts):
    """Return one :class:`BatchResult` of the batches' results, in their order."""
    first = parts[0]
    n = sum(p.n for p in parts)
    metrics = {}
    for key, val in first.metrics.items():
        if isinstance(val, np.ndarray) and val.ndim >= 1 and val.shape[0] == first.n:
            metrics[key] = np.concatenate([p.metrics[key] for p in parts])
        else:
            metrics[key] = val
    return BatchResult(metrics, {}, np.concatenate([p.diverged for p in parts]),
                       np.concatenate([p.diverged_at for p in parts]), first.controller,
                       first.control_rate_hz, n)


def log(msg):
    """Print a progress line on stderr."""
    print(msg, file=sys.stderr, flush=True)


class BatchRunner:
    """
    Run batch-simulator studies in batches, here or on a Dask cluster; a context manager.

    ``workers``: 0 runs in this process; N > 0 starts a ``LocalCluster`` of N single-thread
    worker processes (default: one per core). ``scheduler``: the address of a running Dask
    scheduler (then ``workers`` is not used). ``batch_size``: plants per batch.
    """

    def __init__(self, workers=None, scheduler=None, batch_size=DEFAULT_BATCH_SIZE,
                 progress=log):
        if batch_size < 1:
            raise ClusterError(f'--batch-size must be >= 1, got {batch_size}')
        if workers is not None and workers < 0:
            raise ClusterError(f'--workers must be >= 0, got {workers}')
        if scheduler is not None and not _ADDRESS.match(scheduler):
            raise ClusterError(f'--scheduler {scheduler!r} is not an address like '
                               'tcp://host:8786')
        self.workers = default_workers() if workers is None else int(workers)
        self.scheduler = scheduler
        self.batch_size = int(batch_size)
        self.progress = progress or (lambda msg: None)
        self.client = None
        self.cluster = None

    @property
    def distributed(self):
        """Tell whether the batches go to a Dask cluster."""
        return self.scheduler is not None or self.workers > 0

    def describe(self):
        """Return where the batches run, in words."""
        if self.scheduler:
            return f'the Dask scheduler at {self.scheduler}'
        if self.workers:
            return f'a local Dask cluster of {self.workers} worker process(es), 1 thread each'
        return 'this process (no Dask)'

    def __enter__(self):
        """Start the local cluster or connect to the scheduler."""
        if not self.distributed:
            return self
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError as e:  # pragma: no cover - a dependency of the package
            raise ClusterError(f'dask.distributed is not installed ({e}); use --workers 0')
        logging.getLogger('distributed').setLevel(logging.ERROR)
        try:
            if self.scheduler:
                self.client = Client(self.scheduler, timeout=CONNECT_TIMEOUT_S)
            else:
                self.cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1,
                                            processes=True, host='127.0.0.1',
                                            dashboard_address=None,
                                            silence_logs=logging.ERROR,
                                            # one thread each: the batch's compiled loop
                                            # would use every core in every worker
                                            env={'NUMBA_NUM_THREADS': '1'})
                self.client = Client(self.cluster)
        except (OSError, TimeoutError, ValueError) as e:
            self.close()
            where = self.scheduler or 'a local cluster'
            raise ClusterError(f'cannot connect to {where}: {str(e).splitlines()[0]}') \
                from None
        return self

    def __exit__(self, *exc):
        """Close the client and the local cluster."""
        self.close()

    def close(self):
        """Close the client and the local cluster (if any)."""
        for obj in (self.client, self.cluster):
            if obj is not None:
                try:
                    obj.close()
                except Exception:  # noqa: BLE001 - closing is best effort
                    pass
        self.client = self.cluster = None

    def simulate(self, scenario, duration_s, plants, controller=None, label='batches',
                 motor_limit=None):
        """Return :func:`simulate_batch` of all ``plants``, run batch by batch, in order."""
        slices = split(plants.n, self.batch_size)
        jobs = [(scenario, duration_s, plants.base,
                 {k: v[sl] for k, v in plants.arrays.items()}, controller, motor_limit)
                for sl in slices]
        t0 = time.perf_counter()
        total = len(jobs)
        parts = [None] * total

        def done(i, count):
            self.progress(f'  {label}: batch {i + 1}/{total} done ({count} of {total} '
                          f'finished, {time.perf_counter() - t0:.1f} s)')

        if self.client is None:
            if self.distributed:
                raise ClusterError('BatchRunner.simulate outside its with block')
            for i, job in enumerate(jobs):
                parts[i] = run_one(*job)
                done(i, i + 1)
        else:
            from dask.distributed import as_completed
            futures = [self.client.submit(run_one, *job, pure=False) for job in jobs]
            index = {f.key: i for i, f in enumerate(futures)}
            for count, fut in enumerate(as_completed(futures), 1):
                i = index[fut.key]
                parts[i] = fut.result()
                done(i, count)
        return join(parts)
