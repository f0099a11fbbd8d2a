#!/usr/bin/env bash
# Install geeros into ./.venv with pinned dependencies.
#   scripts/install.sh          runtime only (simulation, reports, server)
#   scripts/install.sh --test   + what the tests need: SymPy, pytest, ruff, mypy,
#                               the cockpit's npm packages and Debian's Chromium
set -euo pipefail
cd "$(dirname "$0")/.."
want_test=0
[[ "${1:-}" == "--test" ]] && want_test=1

py=${PYTHON:-python3}
if [[ ! -x .venv/bin/python ]]; then
  "$py" -m venv .venv
fi
lock=requirements/runtime.lock
((want_test)) && lock=requirements/test.lock
.venv/bin/python -m pip install --quiet --disable-pip-version-check -r "$lock"

# The browser cockpit: TypeScript built by Vite into the Python package.
if command -v npm >/dev/null && [[ -f web/package-lock.json ]]; then
  if ((want_test)) || [[ ! -f src/geeros/server/static/index.html ]]; then
    (cd web && npm ci --no-audit --no-fund --loglevel=error && npm run --silent build)
  fi
fi

.venv/bin/python -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e . 2>/dev/null \
  || .venv/bin/python -m pip install --quiet --disable-pip-version-check --no-deps -e .

if ((want_test)) && ! command -v chromium >/dev/null; then
  # Debian's Chromium for the end-to-end test (Playwright drives it; no browser download).
  if [[ $(id -u) -eq 0 ]]; then
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
  else
    echo "install.sh: chromium is missing and this user cannot apt-get install it" >&2
    exit 1
  fi
fi
