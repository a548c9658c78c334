#!/usr/bin/env bash
# One-time set-up on a fresh machine, sourced by the other scripts (idempotent, safe to re-run).
# - a project venv at .venv (Python packages the project uses: numpy for the PyTorch reference,
#   torch==2.13.0 whose bundled libtorch the tch-based learner links against);
# - LIBTORCH_USE_PYTORCH=1 so torch-sys finds that libtorch, and LD_LIBRARY_PATH for running.
# - a second venv at .venv-cluster for the Ray launcher and its tests (cluster/, docs/cluster.md):
#   ray and pytest only, kept apart from the torch venv so neither pins the other's packages;
#   CLUSTER_PYTHON names its interpreter.
# Nothing here installs Waymax: users who want the real simulator install `waymo-waymax`
# from its own repository (see docs/waymax-backend.md).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"
TORCH_VERSION="2.13.0"

command -v cargo >/dev/null || { echo "setup: cargo not found; install Rust stable (rustup) first" >&2; exit 1; }

# pip fetches every wheel of a resolution before it installs any, and keeps a second copy in its
# cache: for torch's CUDA build that peaks near three times the 4.5 GB it installs, more than some
# machines have free. So resolve once, then install one package per pip call without the cache,
# each wheel deleted before the next is fetched. Arguments: venv, names to leave out (space
# separated), requirements.
install_one_at_a_time() {
    local venv="$1" skip="$2"
    shift 2
    local report
    report="$(mktemp)"
    "$venv/bin/pip" install --quiet --disable-pip-version-check --no-cache-dir \
        --dry-run --ignore-installed --report "$report" "$@"
    local pins
    pins="$("$venv/bin/python" - "$report" "$skip" <<'PY'
import json, sys
skip = set(sys.argv[2].split())
for item in json.load(open(sys.argv[1]))["install"]:
    meta = item["metadata"]
    if meta["name"].lower() not in skip:
        print(f"{meta['name']}=={meta['version']}")
PY
)"
    rm -f "$report"
    local pin
    for pin in $pins; do
        "$venv/bin/pip" install --quiet --disable-pip-version-check --no-cache-dir --no-deps "$pin"
    done
}

needs_torch() {
    # Only the crates that train or run networks depend on tch; set up libtorch when one is a member.
    grep -q '^tch' "$ROOT/Cargo.toml" 2>/dev/null
}

if needs_torch; then
    if [ ! -x "$VENV/bin/python" ]; then
        echo "setup: creating $VENV"
        python3 -m venv "$VENV"
    fi
    if ! "$VENV/bin/python" -c "import torch, sys; import numpy, safetensors; sys.exit(torch.__version__.split('+')[0] != '$TORCH_VERSION')" 2>/dev/null; then
        echo "setup: installing torch==$TORCH_VERSION into $VENV (once; large download, about 4.5 GB installed)"
        # triton compiles kernels for torch.compile, which nothing here uses; torch imports it lazily.
        install_one_at_a_time "$VENV" "triton" "torch==$TORCH_VERSION" numpy safetensors
    fi
    export LIBTORCH_USE_PYTORCH=1
    export PATH="$VENV/bin:$PATH"
    TORCH_LIB="$("$VENV/bin/python" -c 'import torch, os; print(os.path.join(os.path.dirname(torch.__file__), "lib"))')"
    export LD_LIBRARY_PATH="$TORCH_LIB${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
fi

# py_eval embeds Python (pyo3): it links the venv's interpreter, and at run time the loader
# must find that same libpython before any other copy of the same soname (Debian's).
export PYO3_PYTHON="$VENV/bin/python"
PY_LIBDIR="$("$PYO3_PYTHON" -c 'import sysconfig; print(sysconfig.get_config_var("LIBDIR") or "")')"
if ! "$PYO3_PYTHON" -c 'import sysconfig, os, sys; d = sysconfig.get_config_var("LIBDIR"); l = sysconfig.get_config_var("LDLIBRARY"); sys.exit(not os.path.exists(os.path.join(d, l)))'; then
    echo "setup: $PYO3_PYTHON has no shared libpython to link; installing libpython3-dev" >&2
    if [ "$(id -u)" = 0 ]; then
        apt-get update -qq && apt-get install -y -qq libpython3-dev >/dev/null
    else
        echo "setup: run as root, or install your distribution's libpython3-dev" >&2
        exit 1
    fi
fi
# Appended (torch's own libraries stay first); a system folder the loader searches anyway is left out.
case "$PY_LIBDIR" in
    ""|/usr/lib|/usr/lib64|/usr/lib/x86_64-linux-gnu|/usr/lib/aarch64-linux-gnu) ;;
    *) export LD_LIBRARY_PATH="${LD_LIBRARY_PATH:+$LD_LIBRARY_PATH:}$PY_LIBDIR" ;;
esac

# The Ray launcher and its tests (docs/cluster.md) use their own venv, apart from torch's.
CLUSTER_VENV="$ROOT/.venv-cluster"
RAY_VERSION="2.60.0"
PYTEST_VERSION="9.2.0"
if [ ! -x "$CLUSTER_VENV/bin/python" ]; then
    echo "setup: creating $CLUSTER_VENV"
    python3 -m venv "$CLUSTER_VENV"
fi
if ! "$CLUSTER_VENV/bin/python" -c "import ray, pytest, sys; sys.exit(ray.__version__ != '$RAY_VERSION' or pytest.__version__ != '$PYTEST_VERSION')" 2>/dev/null; then
    echo "setup: installing ray==$RAY_VERSION and pytest==$PYTEST_VERSION into $CLUSTER_VENV (once)"
    install_one_at_a_time "$CLUSTER_VENV" "" "ray==$RAY_VERSION" "pytest==$PYTEST_VERSION"
fi
export CLUSTER_PYTHON="$CLUSTER_VENV/bin/python"
