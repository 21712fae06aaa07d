"""Checks compose.yaml without a Docker engine: valid YAML with the keys compose
expects, PostgreSQL with a pg_isready health check, and at least two replicas of
the service image (built by the Dockerfile) on it, each with its own
UAV_REPLICA_ID, the database URL pointing at the postgres service, the binary's
health check and a start that waits for a healthy database. Called from
.ci/service-checks with PyYAML installed."""

import sys
from urllib.parse import urlsplit

import yaml

TOP = {"name", "services", "volumes", "networks", "configs", "secrets", "include", "version"}
SERVICE = {
    "build", "image", "environment", "ports", "volumes", "depends_on", "healthcheck", "restart",
    "stop_grace_period", "stop_signal", "command", "entrypoint", "networks", "user", "deploy",
    "env_file", "expose", "labels", "logging", "profiles", "ulimits", "init", "read_only", "tmpfs",
}
HEALTHCHECK = {"test", "interval", "timeout", "start_period", "start_interval", "retries", "disable"}


def fail(msg):
    print(f"compose.yaml: {msg}", file=sys.stderr)
    sys.exit(1)


def check_keys(where, mapping, allowed):
    if not isinstance(mapping, dict):
        fail(f"{where} is not a mapping")
    unknown = {k for k in mapping if not str(k).startswith("x-")} - allowed
    if unknown:
        fail(f"{where}: unknown keys {sorted(unknown)}")


def check_healthcheck(name, svc, word):
    hc = svc.get("healthcheck")
    check_keys(f"services.{name}.healthcheck", hc, HEALTHCHECK)
    test = hc.get("test")
    if not isinstance(test, list) or test[0] not in ("CMD", "CMD-SHELL") or word not in " ".join(test[1:]):
        fail(f"services.{name}.healthcheck.test must run {word!r}: {test!r}")


def main(path):
    with open(path, encoding="utf-8") as f:
        doc = yaml.safe_load(f)
    check_keys("top level", doc, TOP)
    services = doc.get("services") or fail("no services")
    for name, svc in services.items():
        check_keys(f"services.{name}", svc, SERVICE)
    db = services.get("postgres") or fail("no postgres service")
    if not str(db.get("image", "")).startswith("postgres:15"):
        fail("postgres must run the postgres:15 image")
    check_healthcheck("postgres", db, "pg_isready")
    env_db = db.get("environment", {})
    replicas = {n: s for n, s in services.items() if "UAV_DATABASE_URL" in (s.get("environment") or {})}
    if len(replicas) < 2:
        fail(f"want at least two replicas with UAV_DATABASE_URL, found {sorted(replicas)}")
    ids = [s["environment"].get("UAV_REPLICA_ID") for s in replicas.values()]
    if None in ids or len(set(ids)) != len(ids):
        fail(f"each replica needs its own UAV_REPLICA_ID: {ids}")
    for name, svc in replicas.items():
        if svc.get("build") not in (".", {"context": "."}):
            fail(f"services.{name} must be built by the Dockerfile (build: .)")
        url = urlsplit(svc["environment"]["UAV_DATABASE_URL"])
        if url.scheme != "postgres" or url.hostname != "postgres":
            fail(f"services.{name}: UAV_DATABASE_URL must point at the postgres service: {url.geturl()}")
        if url.username != env_db.get("POSTGRES_USER") or url.password != env_db.get("POSTGRES_PASSWORD"):
            fail(f"services.{name}: UAV_DATABASE_URL's user and password differ from the postgres service's")
        if url.path.lstrip("/") != env_db.get("POSTGRES_DB"):
            fail(f"services.{name}: UAV_DATABASE_URL's database differs from POSTGRES_DB")
        if (svc.get("depends_on") or {}).get("postgres", {}).get("condition") != "service_healthy":
            fail(f"services.{name} must wait for a healthy postgres (depends_on condition service_healthy)")
        check_healthcheck(name, svc, "healthcheck")
        for volume in svc.get("volumes") or []:
            if volume.split(":")[0] not in (doc.get("volumes") or {}):
                fail(f"services.{name}: volume {volume!r} is not declared")
    print(f"compose.yaml: ok (postgres and {len(replicas)} replicas: {', '.join(sorted(replicas))})")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "compose.yaml")
