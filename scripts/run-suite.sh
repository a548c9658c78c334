#!/usr/bin/env bash
# The project's main job (README): set-up, a release build, then the whole pipeline on the
# built-in synthetic corpus. Extra arguments go to `orchestrator run-suite`.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
source scripts/setup.sh
cargo build --release --bin orchestrator
exec target/release/orchestrator run-suite --preset smoke "$@"
