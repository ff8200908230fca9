"""The robot's body (SPEC §6; paper §III-A, Fig. 3): which stroke angles it can reach from
where it stands (``reach``), where to move the cue ball when it can reach none, and the
figure of its reach (``reach_plot``).  Imports physics and ``planner.figures`` only."""
