#!/usr/bin/env bash
# The "Scaling out" figures in docs/performance.md: replicas on one PostgreSQL (benches/replicas.rs),
# on a throwaway database of a local PostgreSQL (.ci/postgres-env starts one).
set -euo pipefail
cd "$(dirname "$0")/.."
source .ci/postgres-env
cargo bench --bench replicas
