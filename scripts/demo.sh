#!/usr/bin/env bash
# Quick start, command 1: install, then simulate the default scenario
# (the robot balancing from 5 degrees, then driving) and write a report.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install.sh
exec .venv/bin/geeros simulate scenarios/default.toml --out out/default "$@"
