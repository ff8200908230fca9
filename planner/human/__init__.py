"""The human (SPEC §7; paper §IV): the model the robot plans with (``model``), how it
chooses (``choice``), the data files of the experiments and stroke logs (``data``), the
fits — κh (``kappa_fit``), fp (``pocket_fit``), γh (``gamma_fit``), the pipeline and the
model file (``fit``), their figures (``plots``) — and online adaptation to one opponent
(``online``).  Imports physics and the planner below it (simulation, robot, game, shots)."""
