#!/usr/bin/env bash
# `cmake --install` into a temporary prefix, then what was installed works from there: the
# files are in place, the systemd unit names the prefix's paths, the installed service
# validates the installed configuration, and the installed simulator finds the installed
# scenarios (one that exists only there).
# Usage: install_test.sh BUILD_DIR
set -euo pipefail
build="${1:?usage: install_test.sh BUILD_DIR}"
prefix="$(mktemp -d /tmp/punctual-install-XXXXXX)"
trap 'rm -rf "$prefix"' EXIT
fail() { echo "install_test: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$prefix" > "$prefix/install.log" 2>&1 ||
  { cat "$prefix/install.log" >&2; fail "cmake --install failed"; }

for f in bin/punctual-service bin/punctual-agent bin/punctual-monitor bin/punctual-sim bin/punctual-dashboard \
         bin/punctual-history etc/punctual/service.yaml etc/punctual/qos/punctual_profiles.xml \
         share/punctual/qos/punctual_profiles.xml share/punctual/scenarios/warehouse.yaml \
         share/punctual/dashboard/index.html share/punctual/dashboard/dashboard.js \
         share/punctual/scenarios/paper_c1.yaml share/punctual/security/make-pki.sh share/punctual/interop/cyclonedds.xml \
         share/doc/punctual/README.md lib/systemd/system/punctual-service.service; do
  [ -e "$prefix/$f" ] || fail "not installed: $f"
done
[ -x "$prefix/share/punctual/security/make-pki.sh" ] || fail "make-pki.sh is not executable"

unit="$prefix/lib/systemd/system/punctual-service.service"
grep -qx "ExecStart=$prefix/bin/punctual-service --config $prefix/etc/punctual/service.yaml" "$unit" ||
  { cat "$unit" >&2; fail "the unit's ExecStart does not name the install prefix"; }
grep -q "@" "$unit" && fail "the unit still holds an unreplaced @VARIABLE@"
# The sharded instances' template and the discovery server's (README "Sites and shards").
shard="$prefix/lib/systemd/system/punctual-service@.service"
[ -e "$shard" ] || fail "not installed: lib/systemd/system/punctual-service@.service"
grep -qx "ExecStart=$prefix/bin/punctual-service --config $prefix/etc/punctual/service.yaml --environments %i" "$shard" ||
  { cat "$shard" >&2; fail "the shard unit's ExecStart does not name the install prefix"; }
discovery="$prefix/lib/systemd/system/punctual-discovery@.service"
[ -e "$discovery" ] || fail "not installed: lib/systemd/system/punctual-discovery@.service"
grep -q "^EnvironmentFile=$prefix/etc/punctual/discovery-%i.env" "$discovery" ||
  { cat "$discovery" >&2; fail "the discovery unit does not name the install prefix"; }
for u in "$shard" "$discovery"; do
  grep -v '^#' "$u" | grep -q "@PUNCTUAL" && fail "$u still holds an unreplaced @VARIABLE@"
done
"$prefix/bin/punctual-service" --config "$prefix/etc/punctual/service.yaml" --environments wh-x \
  --check-config || fail "the installed service rejects --environments"

"$prefix/bin/punctual-service" --config "$prefix/etc/punctual/service.yaml" --check-config ||
  fail "the installed service rejects the installed configuration"

# A scenario that exists only in the installed share folder.
cp "$prefix/share/punctual/scenarios/paper_c1.yaml" "$prefix/share/punctual/scenarios/only_installed.yaml"
(cd "$prefix" && "$prefix/bin/punctual-sim" only_installed -n 2 -s 1 --no-service --no-progress \
   -o "$prefix/out.csv") > "$prefix/sim.log" 2>&1 ||
  { cat "$prefix/sim.log" >&2; fail "the installed punctual-sim did not find its installed scenario"; }
[ "$(wc -l < "$prefix/out.csv")" -ge 3 ] || fail "punctual-sim wrote no task rows"
# The installed dashboard serves the installed page (one marked here), not the source tree's.
echo "<!-- installed-copy -->" >> "$prefix/share/punctual/dashboard/index.html"
"$prefix/bin/punctual-dashboard" --listen 127.0.0.1:0 --domain "${PUNCTUAL_TEST_DOMAIN:-0}" \
  --partition "install-test-$$" > "$prefix/dashboard.log" 2>&1 &
dashboard=$!
for _ in $(seq 100); do grep -q "serving http" "$prefix/dashboard.log" && break; sleep 0.1; done
url="$(grep -o 'http://[^ ]*' "$prefix/dashboard.log" | head -n 1)"
page="$(/usr/bin/python3 -c "import sys, urllib.request; print(urllib.request.urlopen(sys.argv[1]).read().decode())" "$url" || true)"
kill "$dashboard"; wait "$dashboard" || true
[ -n "$url" ] || { cat "$prefix/dashboard.log" >&2; fail "the installed punctual-dashboard did not start"; }
grep -q "installed-copy" <<<"$page" || fail "the installed punctual-dashboard does not serve the installed page"
echo "install_test: ok ($prefix)"
