"""Sweeps and evaluations as Ray tasks.

``dps.ray.sweep(...)`` and ``dps.ray.eval(...)`` take the arguments of :func:`dps.sweep` and
:func:`dps.eval`, cut the work into ``shards`` parts (default: one per CPU of the cluster), run
each part as a Ray task (``dps sweep/eval --shard K/N``) and merge them (``dps merge``): the
records are those of the local call, except an evaluation's ``seconds``.

The tasks run in the caller's working directory, so that paths (and the ``file`` of the records)
mean the same as locally: on a cluster of several machines the scenarios must be on a shared
filesystem at the same path, as for a Slurm array job (``docs/cluster.md``).
"""

from __future__ import annotations

import os
from typing import Any, Optional

import ray

import dps

__all__ = ["eval", "sweep"]


def _in(cwd: str, fn, *args: Any, **kwargs: Any):
    os.chdir(cwd)
    return fn(*args, **kwargs)


@ray.remote(num_cpus=1)
def _sweep_shard(cwd: str, path: str, vary: Any, shard: str, kwargs: dict) -> list:
    return _in(cwd, dps.sweep, path, vary, shard=shard, **kwargs)


@ray.remote(num_cpus=1)
def _eval_shard(cwd: str, paths: Any, shard: str, kwargs: dict) -> list:
    return _in(cwd, dps.eval, paths, shard=shard, **kwargs)


def _shards(shards: Optional[int]) -> int:
    if shards is None:
        shards = int(ray.cluster_resources().get("CPU", 1)) or 1
    if shards < 1:
        raise dps._usage_error(f"shards: {shards} is not a number of shards (at least 1)")
    return shards


def sweep(path: Any, vary: Any, shards: Optional[int] = None, **kwargs: Any) -> list:
    """:func:`dps.sweep` as ``shards`` Ray tasks; the same records."""
    n = _shards(shards)
    cwd = os.getcwd()
    path = os.fspath(path)
    parts = [
        _sweep_shard.remote(cwd, path, vary, f"{k}/{n}", kwargs) for k in range(1, n + 1)
    ]
    return dps.merge(ray.get(parts))


def eval(paths: Any, shards: Optional[int] = None, **kwargs: Any) -> list:  # noqa: A001
    """:func:`dps.eval` as ``shards`` Ray tasks (each with one thread: ``jobs=1``); the same
    records, except ``seconds``."""
    n = _shards(shards)
    cwd = os.getcwd()
    if isinstance(paths, (str, os.PathLike)):
        paths = [paths]
    paths = [os.fspath(p) for p in paths]
    kwargs.setdefault("jobs", 1)
    parts = [_eval_shard.remote(cwd, paths, f"{k}/{n}", kwargs) for k in range(1, n + 1)]
    return dps.merge(ray.get(parts))
