//! Runs a scenario's experiment stages: agent + body + stage control, producing trace records.
