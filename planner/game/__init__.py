"""The game (SPEC §3, §9, §10): players' motor skill and execution noise (``skill``), the
state (``state``), the eight-ball rules over batches of shots (``rules``), what a player is
to the game (``agent``) and whole games between two agents (``runner``).  Imports physics
and ``planner.robot`` (the runner enforces a robot's reach); never the search."""
