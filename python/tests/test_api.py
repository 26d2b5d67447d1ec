"""dps.load, dps.DpsError, Scenario.run -> Run (steps, to_pandas, memory, graph)."""

import sys
import threading
import time

import pytest

import dps
from conftest import cli, json_lines

EXP2 = "scenarios/experiment-2-sim.dps"


def test_a_scenario_that_does_not_check_raises_dps_error_with_code_text_and_spans():
    text = "use std::grid\nbody hand { at: (0, 0) }\nobject cube { colour: red, at: (9, 9) }\n"
    with pytest.raises(dps.DpsError) as info:
        dps.load_str("bad.dps", text)
    e = info.value
    assert e.code.startswith("dps::check::"), e.code
    assert e.code in e.text and "bad.dps" in e.text
    # (9, 9) is outside the default grid: the span points into line 3.
    assert e.spans, e.text
    span = e.spans[0]
    assert span["file"] == "bad.dps" and span["line"] == 3, span
    assert text[span["offset"] : span["offset"] + span["length"]] in text.splitlines()[2]
    assert e.diagnostics[0]["code"] == e.code


def test_a_missing_file_is_an_error_not_a_crash():
    with pytest.raises(dps.DpsError) as info:
        dps.load("scenarios/no-such-file.dps")
    assert info.value.code.startswith("dps::"), info.value.code
    assert "no-such-file.dps" in info.value.text


def test_run_steps_are_the_records_dps_run_trace_writes(tmp_path):
    trace = tmp_path / "trace.jsonl"
    cli("run", EXP2, "--seed", "3", "--quiet", "--trace", trace)
    run = dps.load(EXP2).run(seed=3)
    assert run.records == json_lines(trace.read_text())
    assert run.header["type"] == "header" and run.header["seed"] == 3
    assert run.steps == [r for r in run.records if r["type"] == "step"]
    assert [e["stage"] for e in run.stage_ends] == ["play", "exploit"]
    assert len(run) == sum(e["steps"] for e in run.stage_ends)


def test_weights_excitation_stages_and_readings_are_the_cli_options(tmp_path):
    trace = tmp_path / "trace.jsonl"
    cli(
        "run", EXP2, "--seed", "2", "--quiet", "--trace", trace, "--weights", "similarity=0.7",
        "--excitation", "paper", "--set", "ties=random", "--stage", "play",
    )
    run = dps.load(EXP2).run(
        seed=2, weights={"similarity": 0.7}, excitation="paper", stages=["play"], ties="random"
    )
    assert run.records == json_lines(trace.read_text())
    assert {s["stage"] for s in run.steps} == {"play"}


def test_bad_options_are_usage_errors():
    s = dps.load(EXP2)
    for kwargs, word in [
        ({"excitation": "nope"}, "excitation"),
        ({"weights": {"simlarity": 0.5}}, "weights"),
        ({"stages": ["nope"]}, "stage"),
        ({"ties": "sometimes"}, "set"),
    ]:
        with pytest.raises(dps.DpsError) as info:
            s.run(**kwargs)
        assert info.value.code == "dps::usage", (kwargs, info.value.code)
        assert word in info.value.text, (kwargs, info.value.text)


def test_the_same_seed_gives_the_same_records():
    s = dps.load("scenarios/suite/two-holes.dps")
    assert s.run(seed=5).records == s.run(seed=5).records


def test_to_pandas_has_one_row_per_execution_and_the_chosen_terms():
    run = dps.load(EXP2).run(seed=1)
    df = run.to_pandas()
    assert len(df) == len(run.steps)
    for column in ["stage", "step", "kind", "id", "actions", "excitation", "similarity",
                   "novelty", "habituation", "lambda", "world.cube.at"]:
        assert column in df.columns, column
    first = run.steps[0]
    chosen = next(c for c in first["candidates"] if c["id"] == first["id"])
    assert df.loc[0, "novelty"] == chosen["novelty"]
    assert df.loc[0, "excitation"] == first["excitation"] == chosen["excitation"]
    assert df["step"].tolist() == list(range(1, len(run.steps) + 1))


def test_memory_saves_loads_and_continues_like_memory_in(tmp_path):
    s = dps.load(EXP2)
    play = s.run(seed=4, stages=["play"])
    path = tmp_path / "play.json"
    play.memory.save(path)
    loaded = s.load_memory(path)
    assert (loaded.schemas, loaded.chains, loaded.time) == (
        play.memory.schemas, play.memory.chains, play.memory.time,
    )
    trace = tmp_path / "exploit.jsonl"
    cli("run", EXP2, "--seed", "4", "--quiet", "--stage", "exploit", "--memory-in", path,
        "--trace", trace)
    expected = json_lines(trace.read_text())
    assert s.run(seed=4, stages=["exploit"], memory=path).records == expected
    # A memory given as an object has no file: the header says so, the records are the same.
    for memory in (play.memory, loaded):
        run = s.run(seed=4, stages=["exploit"], memory=memory)
        assert "memory_in" not in run.header and "memory_in" in expected[0]
        assert {**run.header, "memory_in": expected[0]["memory_in"]} == expected[0]
        assert run.records[1:] == expected[1:]


def test_a_memory_from_another_world_is_refused_unless_accepted():
    memory = dps.load(EXP2).run(seed=1).memory
    big = dps.load("scenarios/suite/big-grid.dps")
    with pytest.raises(dps.DpsError) as info:
        big.run(memory=memory)
    assert info.value.code == "dps::run::memory_mismatch", info.value.code


def test_graph_is_a_networkx_digraph_or_dicts(monkeypatch):
    import networkx as nx

    run = dps.load(EXP2).run(seed=1)
    g = run.graph()
    d = run.graph_dict()
    assert isinstance(g, nx.DiGraph)
    assert g.number_of_nodes() == len(d["nodes"]) == run.memory.schemas
    assert g.number_of_edges() == len(d["edges"])
    assert len(g.graph["chains"]) == run.memory.chains
    learned = [n for n, a in g.nodes(data=True) if not a["bootstrap"]]
    assert f"{len(learned)} learned" in run.summary
    monkeypatch.setitem(sys.modules, "networkx", None)
    assert run.graph() == d


def test_the_gil_is_released_while_the_agent_plays():
    done = {}

    def work():
        started = time.perf_counter()
        dps.eval(["scenarios/suite/exp2-four-toys.dps"], seeds="1..6", jobs=1)
        done["seconds"] = time.perf_counter() - started

    t = threading.Thread(target=work)
    gaps, last = [], time.perf_counter()
    t.start()
    while t.is_alive():
        now = time.perf_counter()
        gaps.append(now - last)
        last = now
        time.sleep(0.001)
    t.join()
    assert done["seconds"] > 0.2, "the work is too short to tell"
    # Holding the GIL would stop this loop for the whole call.
    assert max(gaps) < done["seconds"] / 2, (max(gaps), done["seconds"])


SLIP = """use std::grid
property turns: int 0..1 = 0
body hand { at: (1, 0) }
rule slip: on grasp when body b => set b.turns = b.turns + 1
agent { bootstrap grasp }
experiment { stage play { at most 5 } }
"""


def test_a_run_that_fails_raises_and_keeps_what_was_learned():
    # The first grasp counts one turn; the second would count two, outside `turns`'s range.
    s = dps.load_str("slip.dps", SLIP)
    with pytest.raises(dps.DpsError) as info:
        s.run(seed=1)
    e = info.value
    assert e.code == "dps::run::body", e.text
    assert "play" in e.text
    assert e.run is not None and len(e.run.steps) == 1
    assert e.run.steps[0]["actions"] == ["grasp"]
    # The clock counts the failed second execution too, as in the memory `dps run
    # --memory-out` saves from the same run.
    assert e.run.memory.time == 2


def test_a_world_without_stages_is_a_diagnostic():
    with pytest.raises(dps.DpsError) as info:
        dps.load_str("idle.dps", "use std::grid\nbody hand { at: (0, 0) }\n").run()
    assert info.value.code == "dps::run::no_stages"
    assert info.value.run is None
