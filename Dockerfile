# Tessera's image, built with the extras it needs (pyproject.toml): compose.yaml builds two from it,
# the HTTP service (EXTRAS=service) and the simulated workers (EXTRAS=sim), so that neither carries
# what only the other uses (rerun-sdk in neither; MuJoCo only in the workers). docs/compose.md.
#
#   docker build -t tessera:local .                                   # EXTRAS=all: every command
#   docker build --build-arg EXTRAS=service -t tessera-service:local .
#   docker run --rm -p 127.0.0.1:8000:8000 tessera:local               # the service, on its own
#   docker run --rm tessera:local tessera plan "Build the letter L"    # any other tessera command
#
# Python 3.11 on Debian 12 (bookworm), the Debian release whose EGL/OSMesa packages the Makefile
# installs and the tests run with. Pinned to the patch release; add @sha256:... for byte-for-byte builds.
FROM python:3.11.14-slim-bookworm

# Comma-separated extras of pyproject.toml: service, sim, record, all; "" is the planner alone.
ARG EXTRAS=all

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    MUJOCO_GL=egl

# Offscreen OpenGL for MuJoCo, in an image that has it (sim, all): EGL on Mesa's software driver (no
# GPU, no display), OSMesa the fallback (MUJOCO_GL=osmesa); the demo's snapshot renders with it.
RUN case ",$EXTRAS," in *,sim,*|*,all,*) \
        apt-get update \
        && apt-get install -y --no-install-recommends libegl1 libgl1-mesa-dri libosmesa6 \
        && rm -rf /var/lib/apt/lists/* ;; \
    esac

WORKDIR /src

# The dependencies first, read from pyproject.toml (the core and those of EXTRAS, with the extras
# an extra names, such as all), so that a code change does not reinstall the wheels.
COPY pyproject.toml README.md docker/requirements.py ./
RUN python requirements.py "$EXTRAS" > /tmp/requirements.txt \
    && pip install -r /tmp/requirements.txt \
    && rm /tmp/requirements.txt requirements.py

# Then the package itself (the packages of [tool.setuptools.packages.find]).
COPY planner_service ./planner_service
COPY cp_models ./cp_models
COPY prompts ./prompts
COPY agents ./agents
COPY sim ./sim
RUN pip install --no-deps . \
    && cd / && rm -rf /src \
    && tessera --help > /dev/null
WORKDIR /

COPY docker/healthcheck.py /usr/local/bin/tessera-healthcheck
RUN chmod 0755 /usr/local/bin/tessera-healthcheck

# A non-root user; /var/lib/tessera holds the SQLite database (a named volume in compose.yaml takes
# this directory's owner when it is first created) and is the working directory for any output.
RUN useradd --system --uid 10001 --user-group --create-home --home-dir /home/tessera tessera \
    && install -d -o tessera -g tessera -m 0750 /var/lib/tessera
USER tessera
WORKDIR /var/lib/tessera

EXPOSE 8000
HEALTHCHECK --interval=10s --timeout=5s --start-period=30s --retries=5 \
    CMD ["tessera-healthcheck", "http", "http://127.0.0.1:8000/readyz"]

CMD ["tessera", "serve", "--host", "0.0.0.0", "--port", "8000", "--db", "/var/lib/tessera/tessera.db"]
