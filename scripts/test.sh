#!/usr/bin/env bash
# The project's test command (README, CI): set-up, format and lint checks, the whole test suite.
# Tests that need the real WOMD records and golden vectors read them from ../shared
# (override with WOMD_SHARED=/path/to/shared) and say SKIPPED when they are absent.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
source scripts/setup.sh
# A one-off build gains nothing from incremental state (2 GB of it on a fresh clone).
export CARGO_INCREMENTAL="${CARGO_INCREMENTAL:-0}"
cargo fmt --all --check
cargo clippy --workspace --all-targets --quiet -- -D warnings
cargo test --workspace --no-fail-fast
# The Ray launcher's tests (a local cluster on loopback) run the orchestrator that cargo test built.
export ORCHESTRATOR_BIN="${CARGO_TARGET_DIR:-$ROOT/target}/debug/orchestrator"
# Any non-zero exit fails, 5 (no test collected) included: these tests must always run.
"$CLUSTER_PYTHON" -m pytest -q cluster/tests
