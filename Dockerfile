# gridpilot plan service.
#   docker build -t gridpilot .
#   docker run --rm -p 8000:8000 -e GRIDPILOT_API_KEYS='KEY:admin' -v gridpilot-data:/data gridpilot
# The SQLite database lives in /data (a volume); set GRIDPILOT_DATABASE_URL for
# PostgreSQL (postgresql+psycopg://user:password@host/db). Migrations run at start.
# The image binds 0.0.0.0, so `gridpilot serve` refuses to start unless API keys are
# set (GRIDPILOT_API_KEYS or GRIDPILOT_API_KEYS_FILE) or GRIDPILOT_INSECURE=true says
# that anyone reaching the port may write.
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    # numba's on-disk cache, filled at build time so that workers start warm.
    NUMBA_CACHE_DIR=/opt/gridpilot/numba-cache \
    GRIDPILOT_HOST=0.0.0.0 \
    GRIDPILOT_PORT=8000

RUN useradd --create-home --uid 10001 --shell /usr/sbin/nologin gridpilot \
    && mkdir -p /data /opt/gridpilot/numba-cache \
    && chown gridpilot:gridpilot /data

WORKDIR /opt/gridpilot/src
COPY pyproject.toml README.md ./
# src/gridpilot holds the package root and links to the folders copied beside it.
COPY src ./src
COPY plugins ./plugins
COPY selector ./selector
COPY benchmarks ./benchmarks
COPY service ./service
COPY migrations ./migrations
RUN pip install . \
    && rm -rf /opt/gridpilot/src/build

# Compile every installed planner's kernels once (tiny plans), writing numba's cache;
# fail the build if a planner does not warm.
RUN python -c "from gridpilot.service.worker import load_planners, warm_up; \
report = warm_up(load_planners()); print(report); \
assert report and all(v == 'ok' for v in report.values()), report" \
    && chown -R gridpilot:gridpilot /opt/gridpilot/numba-cache

USER gridpilot
WORKDIR /data
EXPOSE 8000

HEALTHCHECK --interval=15s --timeout=3s --start-period=120s --retries=3 \
    CMD ["python", "-c", "import sys, urllib.request; sys.exit(0 if urllib.request.urlopen('http://127.0.0.1:8000/healthz', timeout=2).status == 200 else 1)"]

# The app's lifespan applies the Alembic migrations (GRIDPILOT_MIGRATE=true) before
# it accepts requests.
CMD ["gridpilot", "serve"]
