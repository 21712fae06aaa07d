# Two replicas of the service on one PostgreSQL 15: `docker compose up --build`.
#
# Both replicas serve the same jobs and terrains (README "Scaling out"): a job
# submitted to either runs on whichever has a free worker, its events stream from
# either, and when a replica dies its jobs run on the other once their leases
# (`UAV_LEASE`, 30 s) expire. They are published on ports 8081 and 8082.
#
# A load balancer in front: any HTTP proxy (nginx, HAProxy, Traefik, a cloud load
# balancer) round-robin over replica-a:8080 and replica-b:8080, no sticky sessions
# needed; route only to replicas whose `GET /readyz` answers 200 (503 while one
# drains on shutdown), turn response buffering off for `/v1/jobs/{id}/events`
# (server-sent events; nginx: `proxy_buffering off`), and let the proxy's read
# timeout exceed the SSE keep-alive (15 s). Each replica still enforces its own
# `UAV_MAX_INFLIGHT` and upload limits.
#
# Set POSTGRES_PASSWORD in the environment (or an .env file) for anything but a try.

x-replica: &replica
  build: .
  image: uav-planner:local
  depends_on:
    postgres:
      condition: service_healthy
  restart: unless-stopped
  # SIGTERM drains: running jobs get UAV_DRAIN_BUDGET (10 s) before they are requeued.
  stop_grace_period: 20s
  healthcheck:
    test: ["CMD", "/usr/local/bin/uav-planner", "healthcheck"]
    interval: 15s
    timeout: 5s
    start_period: 10s
    retries: 3

services:
  postgres:
    image: postgres:15
    environment:
      POSTGRES_USER: uav
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:-uav-change-me}
      POSTGRES_DB: uav
    volumes:
      - pgdata:/var/lib/postgresql/data
    restart: unless-stopped
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U uav -d uav"]
      interval: 5s
      timeout: 3s
      retries: 10

  replica-a:
    <<: *replica
    environment:
      UAV_DATABASE_URL: postgres://uav:${POSTGRES_PASSWORD:-uav-change-me}@postgres:5432/uav
      UAV_REPLICA_ID: replica-a
    ports:
      - "8081:8080"
    # The local terrain copy (a cache of the shared terrain bytes).
    volumes:
      - replica-a-data:/data

  replica-b:
    <<: *replica
    environment:
      UAV_DATABASE_URL: postgres://uav:${POSTGRES_PASSWORD:-uav-change-me}@postgres:5432/uav
      UAV_REPLICA_ID: replica-b
    ports:
      - "8082:8080"
    volumes:
      - replica-b-data:/data

volumes:
  pgdata:
  replica-a-data:
  replica-b-data:
