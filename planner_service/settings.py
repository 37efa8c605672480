"""One settings class for every front end; environment variables use the prefix TESSERA_."""

from __future__ import annotations

from pathlib import Path

from pydantic import AliasChoices, Field, SecretStr, field_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

from planner_service.interpret.llm.settings import LLMSettings
from planner_service.store_location import StoreLocation

__all__ = ["Settings"]


class Settings(BaseSettings):
    # validate_by_name: `Settings(db_path=...)` by the field's name, whatever its environment names.
    model_config = SettingsConfigDict(env_prefix="TESSERA_", extra="forbid", validate_by_name=True)

    adapter: str = Field("offline", description="interpreter adapter")
    time_limit_s: float = Field(10.0, gt=0, description="CP-SAT time limit per solve")
    workers: int = Field(2, ge=1, description="CP-SAT search workers")
    seed: int = Field(0, description="CP-SAT random seed")
    replan_threshold: float | None = Field(None, ge=0, description="Lippi's threshold: while executing, shift the plan's "
                                           "times while its makespan stays within (1 + this) of the plan's, else "
                                           "re-allocate (None: the world's replan_threshold, else 0.1)")
    # The service (tessera serve).
    host: str = Field("127.0.0.1", description="HTTP bind address")
    port: int = Field(8000, ge=0, le=65535, description="HTTP port")
    # TESSERA_DB, or TESSERA_DB_PATH as before (TESSERA_DB wins when both are set). Kept as the text
    # given (a URL's password included); store_location() reads it, and says the password masked.
    db_path: str = Field("var/tessera.db", validation_alias=AliasChoices("TESSERA_DB", "TESSERA_DB_PATH"),
                         description="the store: a SQLite file (WAL), or a postgresql:// URL (docs/store.md)")
    db_password_file: Path | None = Field(None, description="a file whose first line is the PostgreSQL password (a "
                                          "Docker secret), for a URL without one: read into PGPASSWORD at start")
    replica: bool = Field(False, description="one of several services on this database (PostgreSQL): no service "
                          "lock; each running mission is dispatched by the replica that holds its lease")
    lease_ttl_s: float = Field(3.0, gt=0.2, le=60, description="a replica's dispatch lease: how long a dead "
                               "replica's missions wait before another takes them over")
    state_dir: Path | None = Field(None, description="where the service keeps its own files (worker-logs/); default: "
                                   "the SQLite file's folder, or var/postgresql-SERVER-DATABASE/ for a URL")
    api_token: SecretStr | None = Field(None, description="when set, every endpoint but health needs 'Authorization: Bearer <token>'")
    api_token_file: Path | None = Field(None, description="or a file whose first line is the token (a Docker secret)")
    insecure: bool = Field(False, description="serve on a host other machines reach without an API token or a Zenoh "
                           "users file (refused otherwise), with a warning at start")
    zenoh_listen: str | None = Field("tcp/127.0.0.1:7447", description="run a Zenoh router listening here")
    zenoh_connect: str | None = Field(None, description="or connect to an external router (zenohd) here")
    zenoh_users: Path | None = Field(None, description="Zenoh users file (user:password per line): its own router "
                                     "admits only these users, under the world's access rules; connecting, the "
                                     "service joins as 'planner'; spawned workers join as their agent ids")
    world_file: Path | None = Field(None, description="world YAML/JSON; default: the lab")
    spawn_workers: bool = Field(False, description="start one simulated worker process per agent")
    worker_speed: float = Field(1.0, ge=0, description="real-time factor of spawned workers (0: as fast as possible)")
    safety: bool = Field(True, description="spawned arms obey a spawned safety monitor (`tessera safety`, docs/safety.md) "
                         "at any worker speed but 0; false runs them without one, with a warning")
    spawn_grace_s: float = Field(3.0, ge=0, le=60, description="on an existing database, how long to wait for a "
                                 "previous run's workers (or hand-started ones) to reconnect before spawning any")
    max_message_bytes: int = Field(8192, ge=256, description="largest request body")
    max_replayed_turns: int = Field(16, ge=1, le=1000, description="an OpenAI history never seen is rebuilt by "
                                    "replaying at most this many mission turns (its last new mission on, before the "
                                    "new message); more is refused (422)")
    read_budget_s: float = Field(2.0, gt=0, le=60, description="longest a chat message may take to be read (interpreted)")
    offload_workers: int = Field(2, ge=1, le=16, description="worker processes for reading messages and planning")
    keep_missions: int | None = Field(1000, ge=1, description="missions kept (the newest); older ones are deleted")
    # Its own prefix, TESSERA_LLM_ (TESSERA_LLM_BASE_URL, ...), rather than a nested TESSERA_LLM__ one.
    llm: LLMSettings = Field(default_factory=LLMSettings, description="network LLM adapters")

    @field_validator("db_path", mode="before")
    @classmethod
    def _a_store_location(cls, value: object) -> str:
        """A path or a postgresql:// URL; any other URL is refused here, never taken for a file."""
        if not isinstance(value, (str, Path, StoreLocation)):
            raise ValueError("a SQLite file path or a postgresql:// URL")
        return StoreLocation.parse(value).text

    def store_location(self) -> StoreLocation:
        return StoreLocation.parse(self.db_path)

    def store_state_dir(self) -> Path:
        """The folder of what lives beside the database: the worker pool's logs (worker-logs/)."""
        return self.state_dir or self.store_location().state_dir()
