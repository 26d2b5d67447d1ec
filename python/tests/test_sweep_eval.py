"""dps.sweep, dps.eval and dps.merge give the records of `dps sweep/eval --json`."""

import pytest

import dps
from conftest import cli, json_lines, without_seconds

EXP1A = "scenarios/experiment-1a-blue-ball.dps"
SUITE = ["scenarios/suite/exp2-one-toy.dps", "scenarios/suite/light-switch.dps"]


def test_sweep_gives_the_cli_json_lines():
    _, out, _ = cli("sweep", EXP1A, "--vary", "similarity=0.5:0.9:0.2", "--json")
    records = dps.sweep(EXP1A, vary="similarity=0.5:0.9:0.2")
    assert records == json_lines(out)
    assert [r["point"] for r in records] == [
        "similarity=0.5", "similarity=0.7", "similarity=0.9",
    ]
    assert dps.sweep(EXP1A, vary={"similarity": (0.5, 0.9, 0.2)}) == records


def test_sweep_shards_merge_into_the_whole_sweep():
    whole = dps.sweep(EXP1A, vary=["similarity=0.5:0.9:0.1", "ties=age,random"])
    parts = [dps.sweep(EXP1A, vary=["similarity=0.5:0.9:0.1", "ties=age,random"], shard=(k, 3))
             for k in (3, 1, 2)]
    assert all(p[0]["type"] == "shard" for p in parts)
    assert sum(len(p) - 1 for p in parts) == len(whole) == 10
    assert dps.merge(parts) == whole


def test_eval_gives_the_cli_json_lines():
    _, out, _ = cli("eval", *SUITE, "--seeds", "1..3", "--json")
    records = dps.eval(SUITE, seeds=range(1, 4))
    assert without_seconds(records) == without_seconds(json_lines(out))
    assert [r["type"] for r in records].count("run") == 6
    assert records[-1]["type"] == "total" and records[-1]["runs"] == 6


def test_eval_shards_merge_into_the_whole_evaluation(tmp_path):
    whole = dps.eval(SUITE, seeds="1..5")
    files = []
    for k in (1, 2):
        _, out, _ = cli("eval", *SUITE, "--seeds", "1..5", "--shard", f"{k}/2")
        files.append(tmp_path / f"{k}.jsonl")
        files[-1].write_text(out)
    assert without_seconds(dps.merge(files)) == without_seconds(whole)
    _, merged, _ = cli("merge", "--json", *files)
    assert without_seconds(json_lines(merged)) == without_seconds(whole)


def test_bad_sweep_and_eval_arguments_are_usage_errors():
    for call in [
        lambda: dps.sweep(EXP1A, vary="similarity=0.9:0.5:0.1x"),
        lambda: dps.sweep(EXP1A, vary="similarity=0.5:0.9:0.1", shard=(3, 2)),
        lambda: dps.eval(SUITE, seeds=[1, 3]),
        lambda: dps.eval(SUITE, seeds="3..1"),
    ]:
        with pytest.raises(dps.DpsError) as info:
            call()
        assert info.value.code == "dps::usage", info.value.text


def test_merging_an_incomplete_set_of_shards_is_an_error():
    part = dps.eval(SUITE, seeds="1..2", shard="1/2")
    with pytest.raises(dps.DpsError) as info:
        dps.merge([part])
    assert info.value.code == "dps::merge::shards"
    assert "missing shards 2/2" in info.value.text
