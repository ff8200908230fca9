"""Data files of the human model (SPEC §7; paper §IV): the two psychological experiments
and a player's stroke log.  The formats are documented, with examples, in
``docs/human-data.md``; this package is the one place that reads and writes them: ``experiments``
(the two psychological experiments), ``strokes`` (stroke logs) and ``jsonl`` (the strict
field-by-field reading both use).

All three are JSON Lines: one JSON object per line, blank lines ignored.  Distances in
metres; angles in radians (``theta_c``, ``aad``) or degrees (``theta_c_deg``, ``aad_deg``),
exactly one of the two.  Loaders are strict: every problem raises ``ValueError`` with the
message ``"<file>:<line>: field '<field>': <problem>"``.

Conventions: larger κ means easier; a ranking lists scenarios easiest first, so rank 1 is
the easiest and rank N the hardest.
"""
