"""The game and the decision: rules, shots and difficulty, probability, kinematics, the
human model and its fitting, the search, agents (SPEC §3–§9)."""
