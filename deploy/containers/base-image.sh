#!/usr/bin/env bash
# Makes the base image of Punctual's containers without any registry: a Debian 12 minbase
# root file system (debootstrap) imported into podman. Does nothing when the image exists
# (it is the cache); FORCE=1 makes it again. Needs root, debootstrap and podman
# (deploy/install-deps.sh installs them).
#
# Usage: deploy/containers/base-image.sh
# Environment: PUNCTUAL_BASE_IMAGE (default localhost/punctual-base:bookworm),
# DEBIAN_MIRROR (default http://deb.debian.org/debian), FORCE (default 0).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
export CONTAINERS_CONF="${CONTAINERS_CONF:-$here/containers.conf}"
image="${PUNCTUAL_BASE_IMAGE:-localhost/punctual-base:bookworm}"
mirror="${DEBIAN_MIRROR:-http://deb.debian.org/debian}"
fail() { echo "base-image: $*" >&2; exit 1; }

command -v podman >/dev/null || fail "podman is not installed (deploy/install-deps.sh installs it)"
if [ "${FORCE:-0}" != "1" ] && podman image exists "$image"; then
  echo "base-image: $image present"
  exit 0
fi
command -v debootstrap >/dev/null || fail "debootstrap is not installed (deploy/install-deps.sh installs it)"
[ "$(id -u)" -eq 0 ] || fail "debootstrap needs root"

root="$(mktemp -d /var/tmp/punctual-rootfs-XXXXXX)"
cleanup() {
  # debootstrap mounts proc and sys inside the target while it runs: never remove through them.
  findmnt -rn -o TARGET | grep "^$root/" | sort -r | xargs -r umount -l || true
  rm -rf --one-file-system "$root"
}
trap cleanup EXIT

echo "base-image: debootstrap --variant=minbase bookworm from $mirror"
start=$SECONDS
# dpkg without an fsync per file, in debootstrap and in every image build after it (what
# Debian's images for Docker do too): a crash mid-install means building the image again.
mkdir -p "$root/etc/dpkg/dpkg.cfg.d"
echo force-unsafe-io > "$root/etc/dpkg/dpkg.cfg.d/90punctual-unsafe-io"
debootstrap --variant=minbase bookworm "$root" "$mirror" > "$root.log" 2>&1 ||
  { tail -n 30 "$root.log" >&2; rm -f "$root.log"; fail "debootstrap failed"; }
rm -f "$root.log"

# apt inside image builds: the release, its updates and security fixes; no recommends, no
# documentation, no package lists or downloaded packages kept in the image.
cat > "$root/etc/apt/sources.list" <<EOF
deb $mirror bookworm main
deb $mirror bookworm-updates main
deb http://deb.debian.org/debian-security bookworm-security main
EOF
cat > "$root/etc/apt/apt.conf.d/90punctual" <<'EOF'
APT::Install-Recommends "false";
APT::Install-Suggests "false";
EOF
cat > "$root/etc/dpkg/dpkg.cfg.d/90punctual-nodoc" <<'EOF'
path-exclude /usr/share/doc/*
path-exclude /usr/share/man/*
path-exclude /usr/share/info/*
path-exclude /usr/share/locale/*
path-include /usr/share/locale/locale.alias
EOF
rm -rf "$root"/var/cache/apt/archives/*.deb "$root"/var/lib/apt/lists/* "$root"/usr/share/doc/* \
       "$root"/usr/share/man/* "$root"/usr/share/locale/*

tar --numeric-owner -C "$root" -c . |
  podman import --change 'CMD ["/bin/bash"]' --change 'ENV LANG=C.UTF-8' \
    --change 'ENV PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin' - "$image" >/dev/null
echo "base-image: $image made in $((SECONDS - start)) s"
