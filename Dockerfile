# syntax=docker/dockerfile:1
# Multi-stage build: a Rust builder, then a slim Debian runtime running as a
# numeric non-root user. The service listens on 0.0.0.0:8080 and keeps its
# SQLite store and terrain files in the /data volume.

FROM rust:1.95-slim-bookworm AS builder
# OpenSSL for TLS to PostgreSQL (native-tls): headers and pkg-config to build.
# Debian's current security update of each package, not a pinned version.
# hadolint ignore=DL3008
RUN apt-get update \
    && apt-get install -y --no-install-recommends pkg-config libssl-dev \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
RUN cargo build --release --locked --bin uav-planner \
    && cp target/release/uav-planner /usr/local/bin/uav-planner

FROM debian:bookworm-slim
# libssl3 for TLS to PostgreSQL, ca-certificates for sslmode=verify-* without sslrootcert.
# hadolint ignore=DL3008
RUN apt-get update \
    && apt-get install -y --no-install-recommends libssl3 ca-certificates \
    && rm -rf /var/lib/apt/lists/*
COPY --from=builder /usr/local/bin/uav-planner /usr/local/bin/uav-planner
RUN mkdir -p /data && chown 10001:10001 /data
USER 10001:10001
ENV UAV_LISTEN=0.0.0.0:8080 \
    UAV_DATA_DIR=/data \
    UAV_JSON_LOGS=true
VOLUME ["/data"]
EXPOSE 8080
STOPSIGNAL SIGTERM
HEALTHCHECK --interval=15s --timeout=5s --start-period=10s --retries=3 \
    CMD ["/usr/local/bin/uav-planner", "healthcheck"]
ENTRYPOINT ["/usr/local/bin/uav-planner"]
CMD ["serve"]
