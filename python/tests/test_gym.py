"""dps.gym.DpsEnv: every shipped world passes Gymnasium's checker; the Dev-PSchema agent plays
in the environment as it plays in `dps run`."""

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import dps
import dps.gym
from conftest import ROOT, SCENARIOS

EXP2 = "scenarios/experiment-2-sim.dps"


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_check_env_passes_for_every_shipped_world(path):
    assert len(SCENARIOS) >= 18
    env = gymnasium.make("dps/World-v0", path=str(path), render_mode="ansi",
                         disable_env_checker=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)


def test_actions_are_every_call_of_the_world():
    env = dps.gym.DpsEnv(EXP2)
    # reach x y over a 5 × 5 grid, grasp, release.
    assert env.action_space == gymnasium.spaces.Discrete(27)
    assert env.calls[0] == "reach 0 0" and env.calls[24] == "reach 4 4"
    assert env.calls[25:] == ["grasp", "release"]
    icub = dps.gym.DpsEnv("scenarios/experiment-2-icub.dps")
    assert isinstance(icub.action_space, gymnasium.spaces.Dict)
    assert icub.action_space["reach.gaze_x"].high == 100.0


def test_observations_are_what_the_sensors_report():
    env = dps.gym.DpsEnv(EXP2)
    obs, info = env.reset(seed=0)
    assert info["stage"] == "play"
    assert sorted(obs) == ["proprioception", "touch", "visual"]
    assert [(o["colour"], int(o["x"]), int(o["y"])) for o in obs["visual"]] == [
        ("red", 1, 3), ("green", 3, 1),
    ]
    assert obs["touch"] == ()
    (hand,) = obs["proprioception"]
    assert (int(hand["x"]), int(hand["y"]), float(hand["grip"])) == (0, 0, 0.0)


def test_the_goal_ends_the_episode_with_reward_one():
    env = dps.gym.DpsEnv(EXP2)
    env.reset(seed=0)
    rewards = []
    for call in ["reach 1 3", "grasp", "reach 3 1"]:
        _, r, terminated, truncated, info = env.step(env.calls.index(call))
        assert info["action"] == call
        rewards.append(r)
        assert not terminated and not truncated
    obs, r, terminated, truncated, _ = env.step("release")
    assert (rewards, r, terminated, truncated) == ([0.0, 0.0, 0.0], 1.0, True, False)
    assert "cube" not in env.state()
    assert len(obs["visual"]) == 1


def test_the_stage_limit_truncates():
    env = dps.gym.DpsEnv(EXP2, stage="exploit")
    env.reset(seed=0)
    assert env.max_steps == 5
    ends = [env.step("grasp")[3] for _ in range(5)]
    assert ends == [False, False, False, False, True]


def test_until_and_reward_can_be_callables():
    env = dps.gym.DpsEnv(EXP2, until=lambda s: s["hand"]["at"] == [4, 4],
                         reward=lambda s, reached: 5.0 if reached else -1.0)
    env.reset(seed=0)
    assert env.step("reach 2 2")[1:3] == (-1.0, False)
    assert env.step("reach 4 4")[1:3] == (5.0, True)


def test_an_unknown_stage_is_an_error():
    with pytest.raises(dps.DpsError) as info:
        dps.gym.DpsEnv(EXP2, stage="nope")
    assert "play" in info.value.text and info.value.code == "dps::usage"


def test_reset_with_a_seed_repeats_the_noise():
    env = dps.gym.DpsEnv("scenarios/experiment-2-icub.dps")
    first, _ = env.reset(seed=7)
    again, _ = env.reset(seed=7)
    assert gymnasium.utils.env_checker.data_equivalence(first, again)


def test_the_dev_pschema_agent_plays_in_the_env_as_in_dps_run():
    run = dps.load(EXP2).run(seed=1, stages=["play"])
    env = dps.gym.DpsEnv(EXP2, stage="play")
    env.reset(seed=0)
    agent = env.dev_pschema_agent(seed=1)
    records, terminated = [], False
    while not terminated:
        _, reward, terminated, truncated, info = env.play(agent)
        records.append(info["record"])
        assert not truncated
    assert reward == 1.0
    keep = ("step", "kind", "id", "actions", "excitation", "success", "learned", "world")
    assert [{k: r[k] for k in keep} for r in records] == [
        {k: s[k] for k in keep} for s in run.steps
    ]
    assert agent.memory.schemas == run.memory.schemas


def test_a_random_agent_is_seeded():
    def episode(seed):
        env = dps.gym.DpsEnv(EXP2)
        env.reset(seed=seed)
        env.action_space.seed(seed)
        return [env.step(env.action_space.sample())[4]["action"] for _ in range(10)]

    assert episode(3) == episode(3)


def test_the_example_plays_both_agents():
    import subprocess
    import sys

    out = subprocess.run(
        [sys.executable, str(ROOT / "python" / "examples" / "random_vs_dev_pschema.py"),
         "--episodes", "2"],
        cwd=ROOT, capture_output=True, text=True, timeout=300,
    )
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert any(l.startswith("random ") for l in lines), out.stdout
    assert any(l.startswith("Dev-PSchema  reached the goal in 2/2") for l in lines), out.stdout


def test_an_action_the_world_refuses_ends_the_episode():
    from test_api import SLIP

    env = dps.gym.DpsEnv(dps.load_str("slip.dps", SLIP))
    env.reset(seed=0)
    assert env.step("grasp")[3] is False
    _, reward, terminated, truncated, info = env.step("grasp")
    assert (reward, terminated, truncated) == (0.0, False, True)
    assert "grasp" in info["error"]
    assert env.state()["hand"]["at"] == [1, 0]
