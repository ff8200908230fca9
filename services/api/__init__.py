"""The REST API's routes, one router per resource, with typed dependencies (``deps``) in
place of handlers reading ``app.state``; ``services.app.create_app`` assembles them.

- ``simulation``: /v1/simulate, /v1/rack, /v1/geometry;
- ``plans``: /v1/plans, /v1/plans/{plan_id}, /v1/tables/{table_id}/suggestions;
- ``opponents``: /v1/opponents/{id}, its observations and fit;
- ``operations``: /healthz, /readyz, /metrics;
- ``dashboard``: / and /dashboard/;
- ``errors``: the 422 and 413 answers.
"""
