# Tessera in containers: the Zenoh router, the HTTP service, one arm worker and one simulated person,
# the safety monitor the arm obeys, and (profile "llm") a local Ollama server. How to run it:
# docs/compose.md.
#
#   docker compose up -d --build                  # router, service, r1, h1, safety
#   docker compose --profile llm up -d --build    # the same, plus Ollama and a one-shot model pull
#   docker compose --profile replicated up -d zenoh postgres replica-a replica-b   # replicas, not the service:
#   docker compose --profile replicated up -d --no-deps worker-r1 worker-h1      # never both on one router
#
# Start order, by health: zenoh (its REST admin answers) -> service (/readyz: Zenoh session up and
# store open) -> the workers (they fetch the world layout from the service over Zenoh).
#
# The router admits only the users of docker/secrets/zenoh-users and enforces who may write what
# (docs/protocol.md); each container gets only its own credentials, as Docker secrets, and the
# service its API token too. Make them once, before the first `up`:
#   tessera router --new-users docker/secrets   (docs/compose.md)
#
# Settings come from the environment (TESSERA_*, the names of planner_service/settings.py and
# planner_service/interpret/llm/settings.py), or from a .env file beside this one. Variables listed without a
# value are passed through from your shell only when set there. Compose-only knobs, not Tessera
# settings: HTTP_PORT, ZENOH_PORT, ZENOH_VERSION, ZENOH_LOG.

# Two images from the one Dockerfile, each with the extras of pyproject.toml it needs: the service
# (the web stack, no MuJoCo, no rerun-sdk) and the workers (MuJoCo and offscreen GL, no web stack).
x-service-image: &service-image
  build:
    context: .
    args:
      EXTRAS: service
  image: tessera-service:local
  init: true

x-worker-image: &worker-image
  build:
    context: .
    args:
      EXTRAS: sim
  image: tessera-worker:local
  init: true

services:
  zenoh:
    # The official router image, pinned to the Zenoh release of the eclipse-zenoh Python package
    # (1.10.x; tests/test_compose.py checks the minor version against the installed package).
    image: eclipse/zenoh:${ZENOH_VERSION:-1.10.2}
    init: true
    restart: unless-stopped
    command: ["-c", "/etc/zenoh/router.json5"]
    volumes:
      - ./docker/zenoh/router.json5:/etc/zenoh/router.json5:ro
    secrets:
      # The users dictionary: transport/auth/usrpwd/dictionary_file in the router config.
      - zenoh-users
    environment:
      RUST_LOG: ${ZENOH_LOG:-info}
    ports:
      # Lets a worker on the host join: tessera worker human --id h2 --zenoh-connect tcp/127.0.0.1:7447
      - "127.0.0.1:${ZENOH_PORT:-7447}:7447"
    healthcheck:
      # The image is Alpine with BusyBox (wget, no curl); the REST plugin listens on the
      # container's loopback only (docker/zenoh/router.json5) and answers once the router runs.
      test: ["CMD", "wget", "-q", "-O", "/dev/null", "http://127.0.0.1:8000/@/*/router"]
      interval: 10s
      timeout: 5s
      retries: 5
      start_period: 5s

  service:
    <<: *service-image
    restart: unless-stopped
    command: ["tessera", "serve", "--host", "0.0.0.0", "--port", "8000",
              "--zenoh-connect", "tcp/zenoh:7447", "--zenoh-users", "/run/secrets/zenoh-planner-users",
              "--db", "/var/lib/tessera/tessera.db"]
    secrets:
      # The service joins as the user planner: a users file holding just that line.
      - zenoh-planner-users
      # The HTTP API's bearer token. The service listens on every interface of its container, so it
      # refuses to start without a token and a users file (README, "Secure by default").
      - tessera-api-token
    environment:
      TESSERA_API_TOKEN_FILE: /run/secrets/tessera-api-token
      # Interpreter: offline (the grammar, no network) unless you choose an LLM adapter.
      TESSERA_ADAPTER: ${TESSERA_ADAPTER:-offline}
      TESSERA_LLM_BASE_URL:
      TESSERA_LLM_MODEL:
      TESSERA_LLM_API_KEY:
      TESSERA_LLM_TIMEOUT_S:
      # Solver: explicit, as on the command line.
      TESSERA_TIME_LIMIT_S: ${TESSERA_TIME_LIMIT_S:-10}
      TESSERA_WORKERS: ${TESSERA_WORKERS:-2}
      TESSERA_SEED: ${TESSERA_SEED:-0}
      # The workers' real-time factor (a positive number), which the workers get as --speed: the
      # dispatcher converts wall time to plan time and sets the mission deadline with it.
      TESSERA_WORKER_SPEED: ${TESSERA_WORKER_SPEED:-1}
    volumes:
      - tessera-data:/var/lib/tessera
    ports:
      - "127.0.0.1:${HTTP_PORT:-8000}:8000"
    depends_on:
      zenoh:
        condition: service_healthy
    healthcheck:
      # Ready, not only alive: the workers need the Zenoh session (and the layout queryable).
      test: ["CMD", "tessera-healthcheck", "http", "http://127.0.0.1:8000/readyz"]
      interval: 10s
      timeout: 5s
      retries: 5
      start_period: 30s

  worker-r1:
    <<: *worker-image
    # The default lab world's arm (planner_service.domain.world.default_world: r1 manipulator, h1 human).
    command: ["tessera", "worker", "manipulator", "--id", "r1",
              "--zenoh-connect", "tcp/zenoh:7447", "--speed", "${TESSERA_WORKER_SPEED:-1}",
              "--zenoh-user", "r1", "--zenoh-password-file", "/run/secrets/zenoh-r1"]
    secrets:
      - zenoh-r1
    restart: on-failure
    depends_on:
      zenoh:
        condition: service_healthy
      service:
        condition: service_healthy
    healthcheck:
      test: ["CMD", "tessera-healthcheck", "alive", "r1", "--zenoh-connect", "tcp/zenoh:7447",
             "--zenoh-user", "r1", "--zenoh-password-file", "/run/secrets/zenoh-r1"]
      interval: 15s
      timeout: 10s
      retries: 3
      start_period: 30s

  worker-h1:
    <<: *worker-image
    # The simulated person: step durations drawn, seeded, from the plan's normal model.
    command: ["tessera", "worker", "human", "--id", "h1",
              "--zenoh-connect", "tcp/zenoh:7447", "--speed", "${TESSERA_WORKER_SPEED:-1}", "--seed", "0",
              "--zenoh-user", "h1", "--zenoh-password-file", "/run/secrets/zenoh-h1"]
    secrets:
      - zenoh-h1
    restart: on-failure
    depends_on:
      zenoh:
        condition: service_healthy
      service:
        condition: service_healthy
    healthcheck:
      test: ["CMD", "tessera-healthcheck", "alive", "h1", "--zenoh-connect", "tcp/zenoh:7447",
             "--zenoh-user", "h1", "--zenoh-password-file", "/run/secrets/zenoh-h1"]
      interval: 15s
      timeout: 10s
      retries: 3
      start_period: 30s

  safety:
    <<: *worker-image
    # The speed and separation monitor (docs/safety.md): the arm stops by itself 200 ms after it last
    # heard it, so it runs beside the workers, as its own Zenoh user. It needs no MuJoCo, only the
    # agents' package, which the workers' image has.
    command: ["tessera", "safety", "--zenoh-connect", "tcp/zenoh:7447",
              "--zenoh-user", "safety", "--zenoh-password-file", "/run/secrets/zenoh-safety"]
    secrets:
      - zenoh-safety
    restart: on-failure
    depends_on:
      zenoh:
        condition: service_healthy
      service:
        condition: service_healthy
    healthcheck:
      # Its liveliness token, tessera/safety/alive, as the arms' planner sees it.
      test: ["CMD", "tessera-healthcheck", "alive", "safety", "--zenoh-connect", "tcp/zenoh:7447",
             "--zenoh-user", "safety", "--zenoh-password-file", "/run/secrets/zenoh-safety"]
      interval: 15s
      timeout: 10s
      retries: 3
      start_period: 30s

  # Optional local LLM server (docker compose --profile llm ...). Point Tessera at it with
  # TESSERA_ADAPTER=ollama TESSERA_LLM_BASE_URL=http://ollama:11434 TESSERA_LLM_MODEL=<the model>.
  ollama:
    image: ollama/ollama:0.35.1
    profiles: ["llm"]
    restart: unless-stopped
    volumes:
      - ollama-models:/root/.ollama
    ports:
      - "127.0.0.1:11434:11434"
    healthcheck:
      test: ["CMD", "ollama", "list"]
      interval: 10s
      timeout: 5s
      retries: 5
      start_period: 10s

  # Pulls TESSERA_LLM_MODEL (default qwen2.5:7b, as in docs/llm.md) into the ollama-models volume,
  # then exits. It needs internet the first time; later runs find the model already there.
  ollama-pull:
    image: ollama/ollama:0.35.1
    profiles: ["llm"]
    command: ["pull", "${TESSERA_LLM_MODEL:-qwen2.5:7b}"]
    environment:
      OLLAMA_HOST: http://ollama:11434
    restart: "no"
    depends_on:
      ollama:
        condition: service_healthy

  # PostgreSQL (docker compose --profile replicated ...): the store for more than one service, one
  # that outlives the host of any of them (docs/store.md). The official image, pinned to the
  # release the tests run against (PostgreSQL numbers its releases MAJOR.MINOR). It listens on the
  # compose network only, as the user tessera with the password of docker/secrets/postgres-password;
  # a service reaches it as --db postgresql://tessera@postgres:5432/tessera with PGPASSWORD set
  # from that file. Move an existing SQLite store into it with `tessera db copy`.
  postgres:
    image: postgres:15.18
    profiles: ["replicated"]
    restart: unless-stopped
    environment:
      POSTGRES_USER: tessera
      POSTGRES_DB: tessera
      POSTGRES_PASSWORD_FILE: /run/secrets/postgres-password
    secrets:
      - postgres-password
    volumes:
      - postgres-data:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "--username", "tessera", "--dbname", "tessera"]
      interval: 10s
      timeout: 5s
      retries: 5
      start_period: 10s

  # Two replicas of the service on that PostgreSQL (--replica; README, "Running more than one"): any
  # answers HTTP for any mission, the one holding a running mission's lease dispatches it, the other
  # takes over within seconds if it dies. They join the router as planner, like the service; the
  # database password comes from its secret (TESSERA_DB_PASSWORD_FILE, read into PGPASSWORD).
  replica-a:
    <<: *service-image
    profiles: ["replicated"]
    restart: unless-stopped
    command: ["tessera", "serve", "--replica", "--host", "0.0.0.0", "--port", "8000",
              "--zenoh-connect", "tcp/zenoh:7447", "--zenoh-users", "/run/secrets/zenoh-planner-users",
              "--db", "postgresql://tessera@postgres:5432/tessera"]
    secrets: [zenoh-planner-users, tessera-api-token, postgres-password]
    environment: &replica-environment
      TESSERA_API_TOKEN_FILE: /run/secrets/tessera-api-token
      TESSERA_DB_PASSWORD_FILE: /run/secrets/postgres-password
      TESSERA_ADAPTER: ${TESSERA_ADAPTER:-offline}
      TESSERA_TIME_LIMIT_S: ${TESSERA_TIME_LIMIT_S:-10}
      TESSERA_WORKER_SPEED: ${TESSERA_WORKER_SPEED:-1}
    ports:
      - "127.0.0.1:8001:8000"
    depends_on: &replica-depends
      zenoh:
        condition: service_healthy
      postgres:
        condition: service_healthy
    healthcheck: &replica-healthcheck
      test: ["CMD", "tessera-healthcheck", "http", "http://127.0.0.1:8000/readyz"]
      interval: 10s
      timeout: 5s
      retries: 5
      start_period: 30s

  replica-b:
    <<: *service-image
    profiles: ["replicated"]
    restart: unless-stopped
    command: ["tessera", "serve", "--replica", "--host", "0.0.0.0", "--port", "8000",
              "--zenoh-connect", "tcp/zenoh:7447", "--zenoh-users", "/run/secrets/zenoh-planner-users",
              "--db", "postgresql://tessera@postgres:5432/tessera"]
    secrets: [zenoh-planner-users, tessera-api-token, postgres-password]
    environment: *replica-environment
    ports:
      - "127.0.0.1:8002:8000"
    depends_on: *replica-depends
    healthcheck: *replica-healthcheck

volumes:
  tessera-data:
  ollama-models:
  postgres-data:

# Zenoh credentials and the API token, from files that `tessera router --new-users docker/secrets`
# writes (git and the image leave docker/secrets/ out). Each container sees only its own, at /run/secrets/<name>.
secrets:
  zenoh-users:
    file: ./docker/secrets/zenoh-users
  zenoh-planner-users:
    file: ./docker/secrets/zenoh-planner-users
  zenoh-r1:
    file: ./docker/secrets/zenoh-r1
  zenoh-h1:
    file: ./docker/secrets/zenoh-h1
  zenoh-safety:
    file: ./docker/secrets/zenoh-safety
  tessera-api-token:
    file: ./docker/secrets/tessera-api-token
  postgres-password:
    file: ./docker/secrets/postgres-password
