"""Pictures of the game with matplotlib: the table and balls in the dashboard's geometry
(``table``), a shot's paths and events and a stroke's aim (``strokes``), whole shot and
plan pictures (``pictures``), game records and their frames (``games``).  Used by the CLI
(``robopool plot``, ``robopool demo``) and the Gymnasium environment's render."""
