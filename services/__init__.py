"""The edges of robopool: where the planner meets clients, the robot and the operator.

- ``app`` + ``api/``: the REST service (``create_app``), one router per resource;
- ``schemas/``: the wire models by resource; ``convert``: every wire ↔ domain converter;
- ``plans``, ``opponents``, ``storage``, ``auth``, ``metrics``: what the routes run on;
- ``bridge/``: the Zenoh bridge; ``sim_robot``: a simulated robot and table on Zenoh;
- ``settings``: every configuration object (``ROBOPOOL_*``);
- ``cli`` + ``commands/``: the ``robopool`` command line; ``io``: its JSON files.

May import physics, planner and workers; nothing imports services.
"""
