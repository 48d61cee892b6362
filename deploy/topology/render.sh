#!/usr/bin/env bash
# Renders the topology pictures of README "Scaling": every deploy/topology/*.dot into a PNG
# beside it (graphviz, in deploy/install-deps.sh). The PNGs are committed, so the README shows
# them without a build; run this after editing a .dot file.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
command -v dot > /dev/null || { echo "render.sh: graphviz is not installed (deploy/install-deps.sh)" >&2; exit 1; }
for f in "$here"/*.dot; do
  dot -Tpng -Gdpi=96 -o "${f%.dot}.png" "$f"
  echo "render.sh: ${f%.dot}.png"
done
