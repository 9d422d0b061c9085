#!/usr/bin/env bash
# Regenerate the "Packaged parameter files" part of docs/parameters.md from the files (tools/param_tables.py).
set -euo pipefail
cd "$(dirname "$0")/.."
head -n "$(grep -n '^## Packaged parameter files' docs/parameters.md | cut -d: -f1)" docs/parameters.md > docs/parameters.md.new
echo >> docs/parameters.md.new
python tools/param_tables.py >> docs/parameters.md.new
mv docs/parameters.md.new docs/parameters.md
