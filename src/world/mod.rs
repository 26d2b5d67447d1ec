//! The rules world: simulates a checked scenario and is a `Body` for the agent.
