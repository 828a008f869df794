# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Plant studies split into batches, run in-process or on a Dask cluster (``montecarlo``, ``tune``).

Every plant is drawn up front from the seed (:func:`.montecarlo.draw_plants`); a study
hands the whole :class:`~..core.batch.PlantBatch` to :meth:`BatchRunner.simulate`, which cuts
it into consecutive batches of ``batch_size`` plants (:func:`split`: the same cut for the
same ``n`` and ``batch_size``, whoever runs it), runs
:func:`~..core.batch.simulate_batch` on each (on the plants' engine, eq. 12 or MuJoCo:
:func:`~..physics.batch_plant`), and joins the results in the plants' order.
Each robot of a batch is computed by element-wise numpy operations of its own, so that the
numbers do not depend on where a batch runs: in this process (``workers=0``), on a
``distributed.LocalCluster`` of ``workers`` processes with one thread each (the default: one
per core; the batch's compiled loop, and MuJoCo's batch, which share the robots among every
core in this process, are given one thread in each worker), or on a running scheduler given by
address (``tcp://host:8786``), whose workers must have this package installed. A line on stderr
reports each finished batch.

Faults are lines, not hangs. An address where no Dask scheduler answers (nothing listens,
or another service does) is one line within :data:`CONNECT_TIMEOUT_S` (:class:`ClusterError`,
exit 2): the scheduler is asked who it is, with a deadline, before a client connects (a
client of a port where an HTTP server listens waits forever). While batches run the
scheduler's workers are watched every :data:`POLL_S`: a worker that leaves is one warning
line, naming the batches it held (the scheduler recomputes them on the others); no worker
left for ``worker_timeout_s`` (or a batch that killed the workers it ran on, Dask's
``KilledWorker``) is one line (:class:`ClusterLost`, exit 1).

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
WORKER_TIMEOUT_S = 30.0   # no worker left this long: the run is lost
POLL_S = 0.5              # how often the scheduler's workers are looked at
_ADDRESS = re.compile(r'(tcp|tls|inproc|ws|wss|ucx)://[^\s:/]+(:\d+)?\Z')


class ClusterError(Exception):
    """A scheduler that cannot be reached or a cluster that cannot start (one line, exit 2)."""


class ClusterLost(Exception):
    """Every worker gone, or a batch that kills its workers, while a run goes on (exit 1)."""


def probe(address, timeout_s=CONNECT_TIMEOUT_S):
    """
    Ask the server at ``address`` who it is; return its identity, or raise :class:`ClusterError`.

    A Dask scheduler answers ``{'type': 'Scheduler', ...}``; anything else (no answer within
    ``timeout_s``, a closed connection, another reply) is not one.
    """
    import asyncio
    from dask.distributed import connect

    async def ask():
        comm = await asyncio.wait_for(connect(address, timeout=timeout_s), timeout_s)
        try:
            await asyncio.wait_for(comm.write({'op': 'identity', 'reply': True}), timeout_s)
            return await asyncio.wait_for(comm.read(), timeout_s)
        finally:
            comm.abort()

    try:
        reply = asyncio.run(ask())
    except (asyncio.TimeoutError, TimeoutError):
        raise ClusterError(f'cannot connect to {address}: no Dask scheduler answered within '
                           f'{timeout_s:g} s (another service, or none, listens there)') \
            from None
    except (OSError, ValueError, EOFError) as e:  # refused, closed, not Dask's framing
        raise ClusterError(f'cannot connect to {address}: '
                           f'{str(e).splitlines()[0] if str(e) else type(e).__name__}') \
            from None
    except Exception as e:  # noqa: BLE001 - whatever the comm raises is one line here
        raise ClusterError(f'cannot connect to {address}: not a Dask scheduler '
                           f'({type(e).__name__})') from None
    if not isinstance(reply, dict) or reply.get('type') != 'Scheduler':
        raise ClusterError(f'cannot connect to {address}: not a Dask scheduler (it answered '
                           f'{str(reply)[:60]!r})')
    return reply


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
    """
    Run :func:`simulate_batch` on one batch (a worker's task); return its result.

    On the plants' engine (:func:`~..physics.batch_plant`: eq. 12's batch, or MuJoCo's).
    """
    from ..physics import batch_plant
    n = len(arrays['mass'])
    return simulate_batch(scenario, duration_s, PlantBatch(base, n, overrides=arrays),
                          controller=controller, motor_limit=motor_limit,
                          plant_factory=batch_plant)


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
    ``worker_timeout_s``: how long a run waits with no worker before it is lost.
    """

    def __init__(self, workers=None, scheduler=None, batch_size=DEFAULT_BATCH_SIZE,
                 progress=log, worker_timeout_s=WORKER_TIMEOUT_S):
        if batch_size < 1:
            raise ClusterError(f'--batch-size must be >= 1, got {batch_size}')
        if workers is not None and workers < 0:
            raise ClusterError(f'--workers must be >= 0, got {workers}')
        if scheduler is not None and not _ADDRESS.match(scheduler):
            raise ClusterError(f'--scheduler {scheduler!r} is not an address like '
                               'tcp://host:8786')
        if not worker_timeout_s > 0.0:
            raise ClusterError(f'--worker-timeout must be > 0, got {worker_timeout_s}')
        self.worker_timeout_s = float(worker_timeout_s)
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
                probe(self.scheduler)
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
            futures = [self.client.submit(run_one, *job, pure=False) for job in jobs]
            for count, (i, part) in enumerate(self._gather(futures, label), 1):
                parts[i] = part
                done(i, count)
        return join(parts)

    def _gather(self, futures, label):
        """
        Yield ``(index, result)`` of each future as it finishes, watching the workers.

        A worker that leaves: one warning line with the batches it held (the scheduler
        recomputes them); no worker for ``worker_timeout_s``, or a batch that killed its
        workers: :class:`ClusterLost`.
        """
        from dask.distributed import TimeoutError as DaskTimeout, wait
        from dask.distributed import KilledWorker
        index = {f.key: i for i, f in enumerate(futures)}
        total = len(futures)
        pending = set(futures)
        workers = set(self._workers())
        held = self._processing()
        suspicious = {}
        alone_since = None
        while pending:
            try:
                finished, pending = wait(pending, timeout=POLL_S, return_when='FIRST_COMPLETED')
            except (DaskTimeout, TimeoutError):
                finished = set()
            for fut in finished:
                try:
                    yield index[fut.key], fut.result()
                except KilledWorker:
                    raise ClusterLost(f'{label}: batch {index[fut.key] + 1}/{total} killed '
                                      'every worker it ran on (Dask gave up on it)') from None
            if not pending:
                return
            now = set(self._workers())
            lost = sorted(workers - now)
            if lost:
                # the batches the scheduler saw die with a worker (each such a batch is
                # "suspicious" once more), beside what the last look found on each
                counts = self._suspicious([f.key for f in pending])
                rose = {k for k, n in counts.items() if n > suspicious.get(k, 0)}
                suspicious.update(counts)
            for gone in lost:
                keys = set(held.get(gone, ())) | (rose if len(lost) == 1 else set())
                batches = sorted(index[k] + 1 for k in keys if k in index)
                what = (f'with batch {", ".join(f"{b}/{total}" for b in batches)} of {label}, '
                        'recomputed on the others' if batches else
                        '(a batch it held, if any, is recomputed on the others)')
                self.progress(f'warning: Dask worker {gone} lost {what} ({len(now)} '
                              f'worker{"s" if len(now) != 1 else ""} left)')
            workers = now
            if workers:
                alone_since = None
                held = self._processing()
            elif alone_since is None:
                alone_since = time.monotonic()
            elif time.monotonic() - alone_since > self.worker_timeout_s:
                raise ClusterLost(f'{label}: every Dask worker is lost ({len(pending)} of '
                                  f'{total} batches unfinished, no worker for '
                                  f'{self.worker_timeout_s:g} s)')

    def _workers(self):
        """Return the addresses of the scheduler's workers now."""
        return self.client.scheduler_info(n_workers=-1)['workers'].keys()

    def _processing(self):
        """Return ``{worker: {task keys}}`` of what each worker is computing now."""
        return {w: set(keys) for w, keys in self.client.processing().items()}

    def _suspicious(self, keys):
        """
        Return ``{key: how many workers died computing it}`` from the scheduler, or ``{}``.

        Read on the scheduler itself (``run_on_scheduler``: its tasks' ``suspicious``
        count); a scheduler that does not run it gives ``{}``.
        """
        def count(dask_scheduler, keys=tuple(keys)):
            tasks = dask_scheduler.tasks
            return {k: tasks[k].suspicious for k in keys if k in tasks}
        try:
            return self.client.run_on_scheduler(count)
        except Exception:  # noqa: BLE001 - a name of the batch is a nicety, not the run
            return {}
