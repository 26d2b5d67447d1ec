"""Dev-PSchema (Kumar, Shaw et al. 2018) from Python.

``dps.load(path)`` checks a ``.dps`` scenario as ``dps check`` does; ``scenario.run(...)`` plays
its experiment as ``dps run`` does and keeps the trace records (``run.steps``, the same records
``dps run --trace`` writes), the memory and the schema graph; ``dps.sweep`` and ``dps.eval``
return the records of ``dps sweep --json`` and ``dps eval --json``. ``dps.gym`` makes a world a
Gymnasium environment and ``dps.ray`` runs sweeps and evaluations as Ray tasks.

Every failure is a :class:`DpsError` (``code``, ``text``, ``spans``), never a crash.
"""

from __future__ import annotations

import json
import os
from typing import Any, Iterable, Mapping, Optional, Sequence, Union

from . import _dps
from ._dps import DpsError, Memory

__all__ = [
    "DpsError",
    "Memory",
    "Run",
    "Scenario",
    "eval",
    "load",
    "load_str",
    "merge",
    "sweep",
]

PathLike = Union[str, "os.PathLike[str]"]


def _usage_error(message: str) -> DpsError:
    """A :class:`DpsError` for a bad argument, shaped like the ones the native module raises."""
    e = DpsError(message)
    e.code = "dps::usage"
    e.message = message
    e.text = f"error: {message}\n"
    e.help = None
    e.spans = []
    e.diagnostics = [
        {"code": e.code, "message": message, "text": e.text, "help": None, "spans": []}
    ]
    return e


def _value(v: Any) -> str:
    """A Python value as the command line writes it (``True`` → ``true``)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    return str(v)


def _weights(weights: Union[None, str, Mapping[str, float]]) -> Optional[str]:
    """``{"similarity": 0.6}`` or ``"similarity=0.6"`` → ``--weights`` text."""
    if weights is None or isinstance(weights, str):
        return weights
    return ",".join(f"{k}={_value(v)}" for k, v in weights.items())


def _sets(switches: Mapping[str, Any]) -> list:
    """Readings given as keywords (``ties="random"``) → ``--set NAME=VALUE`` texts."""
    return [f"{k}={_value(v)}" for k, v in switches.items()]


def _vary(vary: Union[str, Iterable[Any], Mapping[str, Any]]) -> list:
    """``--vary`` axes: ``"similarity=0.5:0.9:0.1"``, a list of those, or a mapping
    ``{"similarity": (0.5, 0.9, 0.1), "ties": ["age", "random"]}``."""
    if isinstance(vary, str):
        return [vary]
    if isinstance(vary, Mapping):
        out = []
        for name, values in vary.items():
            if isinstance(values, str):
                out.append(f"{name}={values}")
            elif isinstance(values, tuple) and len(values) == 3 and all(
                isinstance(x, (int, float)) and not isinstance(x, bool) for x in values
            ):
                out.append(f"{name}={values[0]}:{values[1]}:{values[2]}")
            else:
                out.append(f"{name}={','.join(_value(v) for v in values)}")
        return out
    return [str(v) for v in vary]


def _shard(shard: Union[None, str, Sequence[int]]) -> Optional[str]:
    if shard is None or isinstance(shard, str):
        return shard
    k, n = shard
    return f"{k}/{n}"


def _records(lines: Iterable[str]) -> list:
    return [json.loads(line) for line in lines]


class Run:
    """One run of a scenario's stages: what ``dps run --trace --memory-out`` would keep."""

    def __init__(self, native: "_dps.Run") -> None:
        self._native = native
        #: Every trace record (the header, steps and stage ends) as a dict, in order.
        self.records: list = _records(native.records_json)

    @property
    def header(self) -> dict:
        """The trace's header record: scenario, preset, readings, weights, seed, stages
        (``docs/trace.md``)."""
        return next((r for r in self.records if r.get("type") == "header"), {})

    @property
    def steps(self) -> list:
        """The step records (one per execution), as ``dps run --trace`` writes them."""
        return [r for r in self.records if r.get("type") == "step"]

    @property
    def stage_ends(self) -> list:
        """How each stage ended (``steps``, ``reason``: ``condition`` or ``limit``)."""
        return [r for r in self.records if r.get("type") == "stage_end"]

    @property
    def memory(self) -> Memory:
        """What the agent learned; ``memory.save(path)`` writes it as ``--memory-out``."""
        return self._native.memory

    @property
    def summary(self) -> str:
        """The summary ``dps run`` prints at the end."""
        return self._native.summary

    def graph_dict(self) -> dict:
        """The learned schema graph as ``dps graph --format json --all`` prints it."""
        return json.loads(self._native.graph_json)

    def graph(self):
        """The schema graph as a ``networkx.DiGraph`` (schemas as nodes with their attributes,
        pre/post links as edges, chains in ``G.graph["chains"]``), or as plain dicts
        (``graph_dict()``) when networkx is not installed."""
        g = self.graph_dict()
        try:
            import networkx as nx
        except ImportError:
            return g
        out = nx.DiGraph(chains=g.get("chains", []))
        for node in g.get("nodes", []):
            attrs = {k: v for k, v in node.items() if k != "id"}
            out.add_node(node["id"], **attrs)
        for edge in g.get("edges", []):
            out.add_edge(edge["from"], edge["to"])
        return out

    def rows(self) -> list:
        """One flat dict per execution: the step record's fields, the chosen schema's or
        chain's excitation terms (``similarity``, ``novelty``, ``habituation``, ``lambda``) and
        ``world.ENTITY.PROP`` for the world after it."""
        rows = []
        for s in self.steps:
            row = {k: v for k, v in s.items() if k not in ("candidates", "world", "type")}
            row["actions"] = " → ".join(s["actions"])
            row["learned"] = ",".join(s["learned"])
            chosen = next((c for c in s.get("candidates", []) if c["id"] == s["id"]), None)
            for term in ("similarity", "novelty", "habituation", "lambda"):
                row[term] = chosen[term] if chosen else None
            row["candidates"] = len(s.get("candidates", []))
            for entity, props in s.get("world", {}).items():
                for prop, value in props.items():
                    row[f"world.{entity}.{prop}"] = (
                        tuple(value) if isinstance(value, list) else value
                    )
            rows.append(row)
        return rows

    def to_pandas(self):
        """The steps as a ``pandas.DataFrame``, one row per execution (see :meth:`rows`)."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError(
                "Run.to_pandas() needs pandas: pip install pandas (or use Run.rows())"
            ) from e
        return pd.DataFrame(self.rows())

    def __len__(self) -> int:
        return len(self.steps)

    def __repr__(self) -> str:
        return f"<dps.Run {len(self.steps)} executions>"


class Scenario:
    """A checked scenario; see :func:`load`."""

    def __init__(self, native: "_dps.Scenario") -> None:
        self._native = native

    @property
    def path(self) -> str:
        return self._native.path

    @property
    def stages(self) -> list:
        """The experiment's stage names, in order."""
        return self._native.stages

    def run(
        self,
        seed: int = 0,
        weights: Union[None, str, Mapping[str, float]] = None,
        excitation: Optional[str] = None,
        stages: Optional[Sequence[str]] = None,
        memory: Union[None, Memory, PathLike] = None,
        accept_mismatched_memory: bool = False,
        candidates: bool = True,
        **switches: Any,
    ) -> Run:
        """Play the experiment as ``dps run`` does.

        ``weights`` (``{"similarity": 0.6}`` or ``"similarity=0.6"``), ``excitation`` (a preset:
        ``play``, ``paper``, ``authors``), readings as keywords (``ties="random"``, as
        ``--set``), ``stages`` (names, as ``--stage``) and ``memory`` (a :class:`Memory` or a
        file saved by ``--memory-out``, as ``--memory-in``). The GIL is released while the agent
        plays.
        """
        native_memory = memory if isinstance(memory, Memory) else None
        memory_path = None if memory is None or native_memory is not None else os.fspath(memory)
        try:
            native = self._native.run(
                seed=seed,
                weights=_weights(weights),
                excitation=excitation,
                set=_sets(switches),
                stages=list(stages or []),
                memory=native_memory,
                memory_path=memory_path,
                accept_mismatched_memory=accept_mismatched_memory,
                candidates=candidates,
            )
        except DpsError as e:
            # A run that failed part way (a body error): its records and memory up to the
            # failure are kept on the exception as `e.run`, as `dps run` keeps its trace.
            partial = getattr(e, "partial_run", None)
            e.run = Run(partial) if partial is not None else None
            raise
        return Run(native)

    def load_memory(self, path: PathLike, accept_mismatched_memory: bool = False) -> Memory:
        """A memory file, checked against this scenario as ``--memory-in`` checks it."""
        return self._native.load_memory(os.fspath(path), accept_mismatched_memory)

    def __repr__(self) -> str:
        return f"<dps.Scenario {self.path}>"


def load(path: PathLike) -> Scenario:
    """Load and check a ``.dps`` scenario; a problem raises :class:`DpsError` with every
    diagnostic, as ``dps check`` prints them."""
    return Scenario(_dps.load(os.fspath(path)))


def load_str(name: str, text: str) -> Scenario:
    """Load and check a scenario from text (``name`` is shown in diagnostics)."""
    return Scenario(_dps.load_str(name, text))


def sweep(
    path: PathLike,
    vary: Union[str, Iterable[Any], Mapping[str, Any]],
    seed: int = 0,
    weights: Union[None, str, Mapping[str, float]] = None,
    excitation: Optional[str] = None,
    memory: Optional[PathLike] = None,
    accept_mismatched_memory: bool = False,
    candidates: bool = False,
    shard: Union[None, str, Sequence[int]] = None,
    **switches: Any,
) -> list:
    """``dps sweep PATH --vary … --json``: one record per point of the grid (with ``shard``
    ``(K, N)``, only the K-th of N parts, after a header record, for :func:`merge`)."""
    return _records(
        _dps.sweep(
            os.fspath(path),
            _vary(vary),
            seed=seed,
            weights=_weights(weights),
            excitation=excitation,
            set=_sets(switches),
            memory_path=None if memory is None else os.fspath(memory),
            accept_mismatched_memory=accept_mismatched_memory,
            candidates=candidates,
            shard=_shard(shard),
        )
    )


def eval(  # noqa: A001 - the name of the command
    paths: Union[PathLike, Sequence[PathLike]],
    seeds: Union[str, int, range, Sequence[int]] = "1..20",
    weights: Union[None, str, Mapping[str, float]] = None,
    excitation: Optional[str] = None,
    vary: Union[None, str, Iterable[Any], Mapping[str, Any]] = None,
    jobs: Optional[int] = None,
    shard: Union[None, str, Sequence[int]] = None,
    **switches: Any,
) -> list:
    """``dps eval PATHS --seeds A..B --json``: a ``world`` record per world (and ``vary``
    point) followed by its ``run`` records, then a ``total`` record."""
    if isinstance(paths, (str, os.PathLike)):
        paths = [paths]
    return _records(
        _dps.eval(
            [os.fspath(p) for p in paths],
            seeds=_seeds(seeds),
            weights=_weights(weights),
            excitation=excitation,
            set=_sets(switches),
            vary=[] if vary is None else _vary(vary),
            jobs=jobs,
            shard=_shard(shard),
        )
    )


def _seeds(seeds: Union[str, int, range, Sequence[int]]) -> str:
    """``"1..20"``, ``7``, ``range(1, 21)`` or a list of consecutive seeds → ``--seeds``."""
    if isinstance(seeds, str):
        return seeds
    if isinstance(seeds, int):
        return str(seeds)
    values = list(seeds)
    if not values:
        raise _usage_error("seeds: no seeds were given")
    if values != list(range(values[0], values[0] + len(values))):
        raise _usage_error(
            f"seeds: {values!r} are not consecutive; give a range such as range(1, 21)"
        )
    return f"{values[0]}..{values[-1]}"


def merge(shards: Iterable[Union[Sequence[Mapping[str, Any]], PathLike]]) -> list:
    """``dps merge``: the outputs of the shards ``1/N`` … ``N/N`` of one sweep or evaluation
    (record lists, or files they were written to) merged into the unsharded records."""
    texts = []
    for i, shard in enumerate(shards):
        if isinstance(shard, (str, os.PathLike)):
            with open(shard, encoding="utf-8") as f:
                texts.append((os.fspath(shard), f.read()))
        else:
            texts.append((f"shard #{i + 1}", "\n".join(json.dumps(r) for r in shard)))
    return _records(_dps.merge(texts))
