"""Where a campaign's runs execute: joblib's ``Parallel(return_as="generator_unordered")`` on loky (default) or on
Dask (``joblib.parallel_config(backend="dask")`` on a ``distributed.Client``: ``$DASK_SCHEDULER_ADDRESS`` or
``[dask] address`` when set, else a LocalCluster on 127.0.0.1). The task code is the same for both."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any, TypeVar

from ..errors import ConfigError
from .config import CampaignConfig

__all__ = ["Backend", "open_backend"]

T = TypeVar("T")


@dataclass
class Backend:
    """An open joblib backend (and, for Dask, its client and maybe a local cluster)."""

    name: str
    workers: int
    stack: contextlib.ExitStack
    client: Any = None
    description: dict[str, Any] = field(default_factory=dict)

    def imap_unordered(self, fn: Callable[[T], Any], tasks: list[T]) -> Iterator[Any]:
        from joblib import Parallel, delayed, parallel_config

        if not tasks:
            return iter(())
        if self.name == "dask":
            # joblib's Dask backend refuses inner_max_num_threads; start remote workers with --nthreads 1 and
            # OMP_NUM_THREADS=1 instead (see docs/experiments.md).
            ctx = parallel_config(backend="dask", n_jobs=-1, client=self.client)
        else:
            n = min(self.workers, len(tasks))
            ctx = parallel_config(backend="loky", n_jobs=n, inner_max_num_threads=1)

        def gen() -> Iterator[Any]:
            with ctx:
                yield from Parallel(return_as="generator_unordered")(delayed(fn)(t) for t in tasks)

        return gen()


def open_backend(cfg: CampaignConfig, stack: contextlib.ExitStack) -> Backend:
    if cfg.backend == "loky":
        return Backend("loky", cfg.workers, stack, description={"backend": "loky", "workers": cfg.workers})
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ConfigError(
            ["backend = 'dask' needs dask[distributed] (pip install 'rungait[dask]')"], source="campaign config"
        ) from None
    address = cfg.dask.address or os.environ.get("DASK_SCHEDULER_ADDRESS") or None
    if address:
        from distributed.comm.addressing import get_address_host_port, parse_address
        from distributed.comm.registry import get_backend

        try:
            # A malformed address is refused before a Client exists: a half-built Client hangs at exit.
            get_backend(parse_address(address)[0])
            get_address_host_port(address)
        except ValueError as exc:
            raise ConfigError([f"dask scheduler address {address!r} is malformed: {exc} (use tcp://host:port)"],
                              source="campaign config") from None
        try:
            client = Client(address, timeout=cfg.dask.timeout, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ConfigError(
                [f"dask scheduler {address!r} is unreachable: {exc} (check the address, or unset "
                 "DASK_SCHEDULER_ADDRESS to use a local cluster)"],
                source="campaign config",
            ) from None
        stack.callback(client.close)
        try:
            # a scheduler without workers accepts the tasks and never runs them: check before anything is written
            client.wait_for_workers(1, timeout=cfg.dask.timeout)
        except (OSError, TimeoutError) as exc:
            raise ConfigError(
                [f"dask scheduler {address!r} has no workers (none joined within dask.timeout = "
                 f"{cfg.dask.timeout:g} s: {type(exc).__name__}); start workers with 'dask worker {address} "
                 "--nthreads 1', or unset DASK_SCHEDULER_ADDRESS to use a local cluster"],
                source="campaign config",
            ) from None
        desc = {"backend": "dask", "scheduler": address, "local_cluster": False}
    else:
        kw: dict[str, Any] = {"host": "127.0.0.1"} if cfg.dask.processes else {}
        cluster = LocalCluster(
            n_workers=cfg.workers,
            threads_per_worker=1,
            processes=cfg.dask.processes,
            dashboard_address=None,
            **kw,
        )
        stack.callback(cluster.close)
        client = Client(cluster, set_as_default=False)
        stack.callback(client.close)
        desc = {"backend": "dask", "scheduler": cluster.scheduler_address, "local_cluster": True,
                "workers": cfg.workers, "processes": cfg.dask.processes}
    return Backend("dask", cfg.workers, stack, client=client, description=desc)


