"""The game and the decision (SPEC §3–§10), in subpackages named for their concern.

Import order, lowest first (tests/layout/test_imports.py enforces it; nothing imports
upwards, nothing imports another module's private names):

- ``simulation`` — the ``SimulationBackend`` seam and the in-process backend;
  ``figures`` — matplotlib set up once;
- ``robot/`` — the robot's reach: admissible stroke angles, repositioning, Fig. 3;
- ``game/`` — players' skill and noise, the game state, the rules, the Agent protocol and
  the game runner (which never imports the search);
- ``shots/`` — candidate shots, AAD (geometric / simulated / pot set), difficulty, Ps,
  who judges a pot (``judge``), the strokes a node considers (``actions``), the compiled
  leaf grid;
- ``human/`` — the human model, its choice, its data files, its fits (κh, fp, γh, the
  pipeline, the figures) and online adaptation;
- ``search/`` — the expectiminimax: config and results, tree, leaves, expansion, backup,
  iterative deepening;
- ``agents`` — players built from the above; ``experiments/`` — the paper's studies and
  the synthetic players they use.
"""
