#!/usr/bin/env bash
# levelsets.sample_sdf against the mesh_to_sdf package (benches/peers/mesh_to_sdf_compare.py) in
# a venv of its own: VENV=... reuses one. Needs Debian's libosmesa6 for pyrender's offscreen scans.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="${VENV:-$(mktemp -d)/venv}"
if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
  "$VENV/bin/pip" install -q -r benches/peers/requirements-mesh-to-sdf.txt
  "$VENV/bin/pip" install -q "PyOpenGL==3.1.7" ./crates/python
fi
PYOPENGL_PLATFORM=osmesa "$VENV/bin/python" benches/peers/mesh_to_sdf_compare.py "$@"
