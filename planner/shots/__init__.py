"""Shots at one table state (SPEC §4, §5, §8): candidate direct shots and their geometry
(``candidates``), difficulty measures (``difficulty``), the AAD — geometric estimate
(``geometric_aad``), simulated (``simulated_aad``) and Ps over the simulated pot set
(``pot_set``) — pocket probability (``probability``), who judges a pot (``judge``), the
strokes a player considers at a node (``actions``) and the compiled grid of every shot of
many states (``grid``, the search's leaves).  Imports physics, ``planner.simulation``,
``planner.robot`` and ``planner.game``."""
