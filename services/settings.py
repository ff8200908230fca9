"""The service's configuration: one object, read once from the environment at the edge
(``robopool serve``, the container entry point) and passed down to ``create_app``.

Every field can be set with an environment variable ``ROBOPOOL_<FIELD>`` (case-insensitive),
e.g. ``ROBOPOOL_API_TOKEN``, ``ROBOPOOL_DATA_DIR``.  Nothing here is read at import time.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

from pydantic import AfterValidator, Field, SecretStr, field_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

from physics.table import DEFAULT_PRESET, PRESETS


def known_preset(value: str) -> str:
    """A table preset name, or ValueError naming the choices."""
    if value not in PRESETS:
        raise ValueError(f"unknown table preset {value!r}; choose one of {sorted(PRESETS)}")
    return value


PresetName = Annotated[str, AfterValidator(known_preset)]  # a settings field holding a preset name


class Settings(BaseSettings):
    """Service settings.  Production has no default token: with ``api_token`` unset, the
    state-changing endpoints answer 503 unless ``allow_unauthenticated_writes`` is set
    (what ``robopool serve --dev`` does)."""

    model_config = SettingsConfigDict(env_prefix="ROBOPOOL_", frozen=True)

    host: str = "127.0.0.1"
    port: int = Field(8000, ge=0, le=65535)
    data_dir: Path = Path("./data")
    api_token: SecretStr | None = None
    allow_unauthenticated_writes: bool = False
    read_auth: bool = Field(False, description="require the token on read-only /v1 endpoints too")
    max_concurrent_plans: int = Field(2, ge=1, description="plans computed at once; more get 429 with Retry-After")
    sync_plan_max_s: float = Field(
        15.0, ge=0, le=300, description="plans with a time budget up to this answer 200 at once; longer ones 202 + poll"
    )
    plan_grace_s: float = Field(5.0, ge=0, description="how long past its budget a synchronous request waits before 202")
    shutdown_grace_s: float = Field(10.0, ge=0, description="how long shutdown waits for running plans")
    max_body_bytes: int = Field(262_144, ge=1024, description="request bodies above this get 413")
    backend: Literal["local", "ray", "auto"] = Field(
        "auto", description="where simulations run; auto: Ray when an address is configured (or RAY_ADDRESS), else in-process"
    )
    ray_address: str | None = Field(None, description="Ray cluster address host:port; none with backend=ray: a private local cluster")
    ray_num_cpus: int | None = Field(None, ge=1, description="Ray workers to start (default: the cluster's CPUs)")
    backend_policy: Literal["fail", "fallback-local"] = Field(
        "fail", description="an unreachable Ray cluster: fail (start-up error, /readyz 503 later) or simulate in-process"
    )
    table: PresetName = Field(DEFAULT_PRESET, description="table preset used when a request names none")

    @field_validator("api_token")
    @classmethod
    def _non_empty_token(cls, value: SecretStr | None) -> SecretStr | None:
        if value is not None and not value.get_secret_value():
            return None  # ROBOPOOL_API_TOKEN="" means unset, never "the empty token"
        return value

    @property
    def database_path(self) -> Path:
        """The SQLite file holding plans, observations and opponent models."""
        return self.data_dir / "robopool.sqlite3"
