#!/usr/bin/env bash
# Prints a Kubernetes ConfigMap holding files, one key per file (its base name), for
# `podman kube play --configmap` or `kubectl apply -f` (what `kubectl create configmap
# --from-file` makes, without kubectl).
# Usage: deploy/containers/configmap.sh NAME FILE... > configmap.yaml
set -euo pipefail
[ $# -ge 2 ] || { echo "usage: configmap.sh NAME FILE..." >&2; exit 2; }
name="$1"
shift
printf 'apiVersion: v1\nkind: ConfigMap\nmetadata:\n  name: %s\ndata:\n' "$name"
for f in "$@"; do
  [ -r "$f" ] || { echo "configmap.sh: cannot read $f" >&2; exit 1; }
  printf '  %s: |2\n' "$(basename "$f")"
  sed 's/^/    /; s/^    $//' "$f"
done
