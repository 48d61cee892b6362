#!/usr/bin/env bash
# Builds Punctual's container images without any registry, from a host build:
#   localhost/punctual-base:bookworm   Debian 12 minbase (base-image.sh; made only when missing)
#   localhost/punctual:TAG             the runtime image: every installed executable, the role
#                                      chosen by the command (Containerfile)
#   localhost/punctual-postgres:TAG    PostgreSQL 15 from Debian (Containerfile.postgres)
# The executables are the build's `cmake --install` output; the runtime libraries are the
# Debian packages that provide what they link (found with ldd and dpkg on this machine, the
# same Debian release as the image), so a new executable needs no change here. Unchanged
# layers (the base, the packages) come from podman's cache.
#
# Usage: deploy/containers/build-images.sh [BUILD_DIR]      (default: build)
#        deploy/containers/build-images.sh --prepare          the base and PostgreSQL images
#                                                             only (no build needed; tests/run.sh
#                                                             makes them while it compiles)
# Environment: PUNCTUAL_IMAGE_TAG (default latest), CONTAINERS_CONF (default the project's
# deploy/containers/containers.conf).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
export CONTAINERS_CONF="${CONTAINERS_CONF:-$here/containers.conf}"
prepare=0
if [ "${1:-}" = "--prepare" ]; then prepare=1; shift; fi
tag="${PUNCTUAL_IMAGE_TAG:-latest}"
base="${PUNCTUAL_BASE_IMAGE:-localhost/punctual-base:bookworm}"
fail() { echo "build-images: $*" >&2; exit 1; }

command -v podman >/dev/null || fail "podman is not installed (deploy/install-deps.sh installs it)"
if [ "$prepare" = "0" ]; then
  build="$(cd "${1:-$repo/build}" && pwd)"
  [ -x "$build/bin/punctual-service" ] || fail "no build in $build (cmake --build first)"
fi

# One image build at a time on this machine: runs share podman's storage and the base image.
exec 9> /tmp/punctual-build-images.lock
flock 9

PUNCTUAL_BASE_IMAGE="$base" "$here/base-image.sh"

ctx="$(mktemp -d /var/tmp/punctual-image-XXXXXX)"
trap 'rm -rf "$ctx"' EXIT

# PostgreSQL: nothing of the build in it.
mkdir -p "$ctx/postgres"
cp "$here/Containerfile.postgres" "$here/postgres-entrypoint.sh" "$ctx/postgres/"
start=$SECONDS
podman build --pull=never --format docker --layers -q --build-arg BASE="$base" \
  -f "$ctx/postgres/Containerfile.postgres" -t "localhost/punctual-postgres:$tag" "$ctx/postgres" > /dev/null
echo "build-images: localhost/punctual-postgres:$tag in $((SECONDS - start)) s"
if [ "$prepare" = "1" ]; then
  # The runtime image's first stage (its libraries), cached for the build that follows.
  mkdir -p "$ctx/punctual"
  cp "$here/Containerfile" "$ctx/punctual/"
  start=$SECONDS
  podman build --pull=never --format docker --layers -q --build-arg BASE="$base" \
    --build-arg RUNTIME_PACKAGES= --target deps \
    -f "$ctx/punctual/Containerfile" "$ctx/punctual" > /dev/null
  echo "build-images: the runtime image's libraries in $((SECONDS - start)) s"
  exit 0
fi

mkdir -p "$ctx/punctual"
DESTDIR="$ctx/punctual/root" cmake --install "$build" --prefix /usr/local > "$ctx/install.log" 2>&1 ||
  { cat "$ctx/install.log" >&2; fail "cmake --install failed"; }
rm -rf "$ctx/punctual/root/usr/local/lib/systemd"   # no systemd in a container
install -m 0755 "$here/punctual-healthcheck" "$ctx/punctual/root/usr/local/bin/punctual-healthcheck"

# The Debian packages of the libraries the installed executables link.
libs="$(for exe in "$ctx"/punctual/root/usr/local/bin/*; do
          ldd "$exe" 2>/dev/null | awk '$2 == "=>" && $3 ~ /^\// { print $3 }'
        done | sort -u)"
# One dpkg query for all (each reads the whole package database); a library dpkg does not
# list under that name (a symlink) is looked up by the file it resolves to.
# shellcheck disable=SC2086
owners="$(dpkg -S $libs 2> "$ctx/dpkg.err" || true)"
unlisted="$(sed -n 's/.*no path found matching pattern //p' "$ctx/dpkg.err")"
if [ -n "$unlisted" ]; then
  # shellcheck disable=SC2046
  owners="$owners
$(dpkg -S $(readlink -f $unlisted) 2> "$ctx/dpkg.err")" ||
    { cat "$ctx/dpkg.err" >&2; fail "no Debian package provides a library the executables link"; }
fi
packages="$(echo "$owners" | cut -d: -f1 | sed '/^$/d' | sort -u | tr '\n' ' ')"
[ -n "$packages" ] || fail "found no runtime packages for the installed executables"
echo "build-images: runtime packages: $packages"

cp "$here/Containerfile" "$ctx/punctual/"
start=$SECONDS
podman build --pull=never --format docker --layers -q --build-arg BASE="$base" \
  --build-arg RUNTIME_PACKAGES="$packages" -f "$ctx/punctual/Containerfile" \
  -t "localhost/punctual:$tag" "$ctx/punctual" > /dev/null
echo "build-images: localhost/punctual:$tag in $((SECONDS - start)) s"
# The runtime images this tag replaced, unless a container still uses them.
podman image prune -f --filter label=io.punctual.image=runtime > /dev/null 2>&1 || true
