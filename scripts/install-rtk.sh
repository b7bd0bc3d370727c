#!/usr/bin/env bash
# Installs RTK (the PyPI package itk-rtk, with ITK) into a virtual environment
# for the benchmark's RTK reference point (tools/rtk_joseph.py).
# Usage: scripts/install-rtk.sh [VENV_DIR]   (default: .venv-rtk, gitignored)
# `gjp bench` looks for VENV_DIR/bin/python (or --rtk-python) and goes on without RTK
# when it is absent.
set -euo pipefail
venv="${1:-$(dirname "$0")/../.venv-rtk}"
python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --upgrade pip
"$venv/bin/python" -m pip install --quiet itk-rtk numpy
"$venv/bin/python" -c "import itk; from itk import RTK as rtk; print('RTK', itk.Version.GetITKVersion())"
