# ResetLab: docker run -p 8000:8000 -p 8080:8080 IMAGE  ->  http://localhost:8000/
# A thin mirror of the README's commands: npm ci + npm run build (frontend), uv sync --frozen (backend).

FROM node:20-bookworm-slim AS frontend
WORKDIR /src/frontend
COPY frontend/package.json frontend/package-lock.json ./
RUN npm ci --no-audit --no-fund --loglevel=error
COPY frontend/ ./
# builds into /src/static (vite outDir ../static)
RUN npm run build

FROM python:3.11-slim-bookworm AS runtime
ENV PYTHONUNBUFFERED=1 \
    UV_PROJECT_ENVIRONMENT=/app/.venv \
    UV_COMPILE_BYTECODE=1 \
    NUMBA_CACHE_DIR=/tmp/numba-cache
RUN pip install --no-cache-dir uv==0.13.14 \
    && useradd --create-home --uid 10001 resetlab
WORKDIR /app
COPY pyproject.toml uv.lock README.md ./
COPY backend/ backend/
RUN uv sync --frozen --no-dev
COPY --from=frontend /src/static/ static/
USER 10001
EXPOSE 8000 8080
HEALTHCHECK --interval=30s --timeout=5s CMD ["/app/.venv/bin/python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/api/health', timeout=4)"]
CMD ["/app/.venv/bin/resetlab", "serve", "--host", "0.0.0.0", "--port", "8000", "--viser-port", "8080"]
