#!/usr/bin/env bash
# Interoperability with the tools users have: meshes made by Gmsh itself, and
# output read back by VTK's own reader (through pyvista, as ParaView does).
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="${MPM_VENV:-target/venv}"
if [ ! -x "$VENV/bin/python" ]; then
    python3 -m venv "$VENV"
fi
"$VENV/bin/pip" install --quiet --disable-pip-version-check -r scripts/requirements.txt
cargo build --release --quiet
"$VENV/bin/python" scripts/interop.py "$@"
