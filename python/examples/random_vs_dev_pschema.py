"""A random agent and the Dev-PSchema agent in the same Gymnasium environment.

    python python/examples/random_vs_dev_pschema.py [WORLD.dps] [--episodes N] [--seed S]

Each agent plays N episodes of the world's goal stage (default: Experiment 2 in the simulator,
dropping the cube into the hole). The random agent samples the action space; the Dev-PSchema
agent chooses schemas and chains by excitation and keeps its memory from one episode to the
next, as the paper's exploit stage does. Printed: how often and how fast each reached the goal.
"""

import argparse
import statistics

import dps.gym


def play(env, choose, episodes, seed):
    lengths = []
    for episode in range(episodes):
        env.reset(seed=seed + episode)
        steps, terminated, truncated = 0, False, False
        while not (terminated or truncated):
            _, _, terminated, truncated, _ = choose()
            steps += 1
        lengths.append(steps if terminated else None)
    return lengths


def report(name, lengths):
    reached = [n for n in lengths if n is not None]
    median = statistics.median(reached) if reached else "-"
    print(f"{name:<12} reached the goal in {len(reached)}/{len(lengths)} episodes; "
          f"median executions to it: {median}; per episode: {lengths}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("world", nargs="?", default="scenarios/experiment-2-sim.dps")
    parser.add_argument("--episodes", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    env = dps.gym.DpsEnv(args.world)
    print(f"{args.world}: stage `{env.stage}`, {env.action_space}, at most {env.max_steps} "
          "executions an episode")

    env.action_space.seed(args.seed)
    report("random", play(env, lambda: env.step(env.action_space.sample()),
                          args.episodes, args.seed))

    agent = env.dev_pschema_agent(seed=args.seed)
    report("Dev-PSchema", play(env, lambda: env.play(agent), args.episodes, args.seed))
    print(f"the Dev-PSchema agent's memory: {agent.memory}")


if __name__ == "__main__":
    main()
