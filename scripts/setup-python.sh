#!/usr/bin/env bash
# The Python packages the tests read result files with, the way researchers
# do: VTK's vtkHDFReader (what ParaView uses), PyVista, h5py and matplotlib
# (examples/fig4.py); the Prometheus project's parser of /metrics
# (prometheus-client); the OpenAPI validator and JSON Schema checker the
# API's answers are held to (openapi-spec-validator, jsonschema). From
# PyPI, pinned, in a virtual environment of the tests' own
# (target/python-tests, about 0.8 GB; `cargo clean` removes it and the next
# run makes it again).
# Idempotent and quick once made; `make test` and `make check` call it.
set -euo pipefail
cd "$(dirname "$0")/.."

venv=target/python-tests
packages=(vtk==9.7.2 pyvista==0.49.3 h5py==3.16.0 matplotlib==3.11.2 prometheus-client==0.23.1
  openapi-spec-validator==0.9.0 jsonschema==4.26.0)
stamp="$venv/.packages"

if [ -x "$venv/bin/python" ] && [ "$(cat "$stamp" 2>/dev/null)" = "${packages[*]}" ]; then
  exit 0
fi
command -v python3 >/dev/null || { echo "setup-python: python3 not found" >&2; exit 1; }
echo "setup-python: installing ${packages[*]} into $venv" >&2
rm -rf "$venv"
mkdir -p target
python3 -m venv "$venv"
"$venv/bin/pip" install --quiet --disable-pip-version-check "${packages[@]}"
echo "${packages[*]}" > "$stamp"
