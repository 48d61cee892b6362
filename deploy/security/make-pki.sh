#!/usr/bin/env bash
# make-pki.sh OUTDIR [--agents N | --robots ID,ID,...] [--environments ID,...] [--partition PATTERN]
#                    [--domains MIN-MAX] [--days D] [--rtps-protection NONE|SIGN|ENCRYPT] [--force]
#
# Creates a DDS Security PKI for the Punctual data space (README.md in this folder):
# an identity CA and a permissions CA (ECDSA prime256v1), one identity certificate per
# participant (service, agent-1..agent-N, dashboard, fleet-manager, simulator), and the governance and
# permissions documents for our topics, signed by the permissions CA (S/MIME, text).
#
#   OUTDIR/identity_ca.pem           identity CA certificate (every participant)
#   OUTDIR/permissions_ca.pem        permissions CA certificate (every participant)
#   OUTDIR/governance.xml  .p7s      governance, plain and signed (load the .p7s)
#   OUTDIR/permissions.xml .p7s      permissions of every participant, plain and signed
#   OUTDIR/<name>/cert.pem key.pem   a participant's certificate and private key
#   OUTDIR/private/                  the CA keys: keep them off the robots and hosts
#
# Options:
#   --agents N          agent identities agent-1 .. agent-N (default 3), agent-<n> bound to
#                       robot id robot-<n>: its grant allows publishing the agent topics only
#                       in that robot's partition, <partition>/robot/robot-<n>
#   --robots ID,...     the robot ids of agent-1, agent-2, ... instead (their number is N)
#   --environments ID,... shards by environment (dds.environments): the environment of
#                       agent-1, agent-2, ... (one id: every agent's). agent-<n> may then
#                       publish only in <partition>/env/<env>/robot/<robot> and read only
#                       <partition>/env/<env>; without it, the unsharded partitions as above.
#                       The service, dashboard, fleet-manager and simulator grants always
#                       cover every environment's partitions too (<partition>/env/*).
#   --partition PATTERN DDS partitions the grants allow, fnmatch pattern (default '*'; the
#                       default partition is the empty string, which '*' matches)
#   --domains MIN-MAX   DDS domain ids the documents cover (default 0-232)
#   --days D            validity of certificates and grants, days (default 3650)
#   --rtps-protection K whole-message protection on top of the per-submessage one (default
#                       NONE: every topic's data and metadata are encrypted anyway)
#   --force             replace an existing PKI in OUTDIR
set -euo pipefail

usage() { sed -n '2,3p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }

outdir=""
agents=3
robots=""
environments=""
partition='*'
domains="0-232"
days=3650
rtps_protection=NONE
force=0
while [ $# -gt 0 ]; do
  case "$1" in
    --agents) agents="${2:?--agents needs a value}"; shift 2 ;;
    --robots) robots="${2:?--robots needs a value}"; shift 2 ;;
    --environments) environments="${2:?--environments needs a value}"; shift 2 ;;
    --partition) partition="${2?--partition needs a value}"; shift 2 ;;
    --domains) domains="${2:?--domains needs a value}"; shift 2 ;;
    --days) days="${2:?--days needs a value}"; shift 2 ;;
    --rtps-protection) rtps_protection="${2:?--rtps-protection needs a value}"; shift 2 ;;
    --force) force=1; shift ;;
    -h|--help) usage ;;
    -*) echo "make-pki: unknown option $1" >&2; usage ;;
    *) if [ -n "$outdir" ]; then usage; fi; outdir="$1"; shift ;;
  esac
done
[ -n "$outdir" ] || usage
case "$agents" in ''|*[!0-9]*) echo "make-pki: --agents: not a number: $agents" >&2; exit 2 ;; esac
robot_ids=()
if [ -n "$robots" ]; then
  IFS=',' read -r -a robot_ids <<<"$robots"
  for r in "${robot_ids[@]}"; do
    # A robot id becomes a DDS partition name and XML text: no wildcard, no markup, no space.
    case "$r" in ''|*[!A-Za-z0-9._-]*)
      echo "make-pki: --robots: want ids of letters, digits, '.', '_' and '-', got '$r'" >&2; exit 2 ;;
    esac
  done
  agents=${#robot_ids[@]}
else
  for ((n = 1; n <= agents; n++)); do robot_ids+=("robot-$n"); done
fi
env_ids=()
if [ -n "$environments" ]; then
  IFS=',' read -r -a env_ids <<<"$environments"
  for e in "${env_ids[@]}"; do
    # An environment id becomes a DDS partition name (environment_partition()) and XML text.
    case "$e" in ''|*[!A-Za-z0-9._-]*)
      echo "make-pki: --environments: want ids of letters, digits, '.', '_' and '-', got '$e'" >&2; exit 2 ;;
    esac
  done
  if [ "${#env_ids[@]}" -eq 1 ]; then
    for ((n = 1; n < agents; n++)); do env_ids+=("${env_ids[0]}"); done
  elif [ "${#env_ids[@]}" -ne "$agents" ]; then
    echo "make-pki: --environments: want one id, or one per agent ($agents), got ${#env_ids[@]}" >&2
    exit 2
  fi
fi
case "$rtps_protection" in NONE|SIGN|ENCRYPT) ;; *)
  echo "make-pki: --rtps-protection: want NONE, SIGN or ENCRYPT, got $rtps_protection" >&2; exit 2 ;;
esac
case "$days" in ''|*[!0-9]*|0) echo "make-pki: --days: not a positive number: $days" >&2; exit 2 ;; esac
if ! [[ "$domains" =~ ^([0-9]+)-([0-9]+)$ ]] || [ "${BASH_REMATCH[1]}" -gt "${BASH_REMATCH[2]}" ] ||
   [ "${BASH_REMATCH[2]}" -gt 232 ]; then
  echo "make-pki: --domains: want MIN-MAX within 0-232, got $domains" >&2; exit 2
fi
domain_min="${BASH_REMATCH[1]}"
domain_max="${BASH_REMATCH[2]}"
case "$partition" in *'<'*|*'>'*|*'&'*) echo "make-pki: --partition: no XML markup" >&2; exit 2 ;; esac
command -v openssl >/dev/null || { echo "make-pki: openssl not found (deploy/install-deps.sh)" >&2; exit 1; }

mkdir -p "$outdir"
outdir="$(cd "$outdir" && pwd)"
if [ -e "$outdir/identity_ca.pem" ] && [ "$force" -ne 1 ]; then
  echo "make-pki: $outdir already holds a PKI; pass --force to replace it" >&2
  exit 1
fi
umask 077
mkdir -p "$outdir/private"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

ec_key() { openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:prime256v1 \
             -pkeyopt ec_param_enc:named_curve -out "$1" 2>/dev/null; }

# A self-signed CA: ca <file-stem> <common name> <key usage>
ca() {
  ec_key "$outdir/private/$1_key.pem"
  openssl req -new -x509 -sha256 -days "$days" -key "$outdir/private/$1_key.pem" \
    -subj "/O=Punctual/CN=$2" \
    -addext "basicConstraints=critical,CA:TRUE" \
    -addext "keyUsage=critical,$3" \
    -out "$outdir/$1.pem"
}
ca identity_ca "Punctual Identity CA" "keyCertSign,cRLSign"
# The permissions CA signs the two documents itself (S/MIME), so it also needs
# digitalSignature: OpenSSL's S/MIME verification refuses a signer without it.
ca permissions_ca "Punctual Permissions CA" "keyCertSign,cRLSign,digitalSignature"

cat >"$work/leaf.ext" <<'EOF'
basicConstraints=critical,CA:FALSE
keyUsage=critical,digitalSignature,keyAgreement
subjectKeyIdentifier=hash
authorityKeyIdentifier=keyid
EOF

participants=(service dashboard fleet-manager simulator)
for ((n = 1; n <= agents; n++)); do participants+=("agent-$n"); done

# One identity: its key, a request, the certificate signed by the identity CA.
serial=1
for name in "${participants[@]}"; do
  mkdir -p "$outdir/$name"
  ec_key "$outdir/$name/key.pem"
  openssl req -new -sha256 -key "$outdir/$name/key.pem" -subj "/O=Punctual/CN=$name" \
    -out "$work/$name.csr"
  serial=$((serial + 1))
  openssl x509 -req -sha256 -days "$days" -in "$work/$name.csr" \
    -CA "$outdir/identity_ca.pem" -CAkey "$outdir/private/identity_ca_key.pem" \
    -set_serial "$serial" -extfile "$work/leaf.ext" -out "$outdir/$name/cert.pem" 2>/dev/null
done

# ---- governance: every topic protected, no unauthenticated participant ----------------
cat >"$outdir/governance.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- Punctual DDS Security governance (generated by deploy/security/make-pki.sh). -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id_range>
          <min>$domain_min</min>
          <max>$domain_max</max>
        </id_range>
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>$rtps_protection</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF

# ---- permissions: who may publish and subscribe what ------------------------------------
# Topic names: service/dds/include/punctual/dds/Names.hpp; flows: idl/README.md.
agent_pub="punctual_task_started punctual_task_progress punctual_goal_reached punctual_task_finished"
service_sub="$agent_pub punctual_auxiliary_command punctual_estimate_request"
service_pub="punctual_prediction punctual_outcome punctual_environment_summary punctual_estimate_reply punctual_early_warning punctual_task_accepted"
# Agents read the service's acknowledgement of their tasks, nothing else.
agent_sub="punctual_task_accepted"
dashboard_sub="punctual_prediction punctual_outcome punctual_environment_summary punctual_estimate_reply punctual_task_progress punctual_early_warning punctual_task_accepted"
fleet_pub="punctual_auxiliary_command punctual_estimate_request"
fleet_sub="punctual_prediction punctual_outcome punctual_environment_summary punctual_estimate_reply punctual_early_warning punctual_task_accepted"

# A day back, so that a host whose clock is a little behind accepts the grants at once.
not_before="$(date -u -d '-1 day' +%Y-%m-%dT%H:%M:%S)"
not_after="$(date -u -d "+$days days" +%Y-%m-%dT%H:%M:%S)"

# The partitions of one robot's own events (service/dds: robot_partition()), and of all:
# robot_partitions <robot id> [environment].
robot_partitions() {
  local env="${2:-}"
  local infix="${env:+env/$env/}"
  echo "$partition/${infix}robot/$1"
  # '*' also stands for the default partition "", under which a robot's is robot/<id>.
  if [ "$partition" = '*' ]; then echo "${infix}robot/$1"; fi
}
# The partition an agent of environment <env> reads in (its service's outputs).
environment_partitions() {
  echo "$partition/env/$1"
  if [ "$partition" = '*' ]; then echo "env/$1"; fi
}
all_robots="$partition/robot/*"
# Every environment's partitions, robots' included (fnmatch's '*' also matches '/').
all_environments="$partition/env/*"
if [ "$partition" = '*' ]; then all_environments="$all_environments env/*"; fi

# criteria <publish|subscribe> <partitions, space-separated> <topics...>
criteria() {
  local kind="$1" parts="$2"; shift 2
  [ $# -gt 0 ] || return 0
  echo "        <$kind>"
  echo "          <topics>"
  for t in "$@"; do echo "            <topic>$t</topic>"; done
  echo "          </topics>"
  echo "          <partitions>"
  local -a list
  read -r -a list <<<"$parts"  # split on spaces, no pathname expansion of the patterns
  for p in "${list[@]}"; do echo "            <partition>$p</partition>"; done
  echo "          </partitions>"
  echo "        </$kind>"
}

# grant <name> <publish topics> <subscribe topics> [publish partitions] [subscribe partitions]
grant() {
  local name="$1" pub="$2" sub="$3" pub_parts="${4:-$partition}" sub_parts="${5:-$partition}"
  local subject
  # The subject exactly as the certificate carries it (RFC 2253), which Fast DDS compares.
  subject="$(openssl x509 -in "$outdir/$name/cert.pem" -noout -subject -nameopt RFC2253 |
             sed 's/^subject=//')"
  cat <<EOF
    <grant name="punctual_$name">
      <subject_name>$subject</subject_name>
      <validity>
        <not_before>$not_before</not_before>
        <not_after>$not_after</not_after>
      </validity>
      <allow_rule>
        <domains>
          <id_range>
            <min>$domain_min</min>
            <max>$domain_max</max>
          </id_range>
        </domains>
EOF
  # shellcheck disable=SC2086
  criteria publish "$pub_parts" $pub
  # shellcheck disable=SC2086
  criteria subscribe "$sub_parts" $sub
  cat <<EOF
      </allow_rule>
      <default>DENY</default>
    </grant>
EOF
}

{
  cat <<'EOF'
<?xml version="1.0" encoding="UTF-8"?>
<!-- Punctual DDS Security permissions (generated by deploy/security/make-pki.sh).
     Anything not allowed here is denied. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
EOF
  # The service and dashboards read the agents' topics in every robot's partition too.
  # Each also in every environment's partitions (shards: dds.environments).
  grant service "$service_pub" "$service_sub" "$partition $all_environments" \
    "$partition $all_robots $all_environments"
  grant dashboard "" "$dashboard_sub" "$partition $all_environments" \
    "$partition $all_robots $all_environments"
  grant fleet-manager "$fleet_pub" "$fleet_sub" "$partition $all_environments" \
    "$partition $all_environments"
  # punctual-sim over the full stack: its robots' agents and its fleet manager on one
  # participant; it speaks for every simulated robot.
  grant simulator "$agent_pub $fleet_pub" "$fleet_sub" "$partition $all_environments" \
    "$partition $all_environments"
  # An agent publishes only in its own robot's partition (in its environment's, with
  # --environments): the service then refuses, from it, events of any other robot, and
  # its access control refuses it a writer in another environment.
  for ((n = 1; n <= agents; n++)); do
    env="${env_ids[$((n - 1))]:-}"
    if [ -n "$env" ]; then
      grant "agent-$n" "$agent_pub" "$agent_sub" \
        "$(robot_partitions "${robot_ids[$((n - 1))]}" "$env" | tr '\n' ' ')" \
        "$(environment_partitions "$env" | tr '\n' ' ')"
    else
      grant "agent-$n" "$agent_pub" "$agent_sub" "$(robot_partitions "${robot_ids[$((n - 1))]}" | tr '\n' ' ')"
    fi
  done
  cat <<'EOF'
  </permissions>
</dds>
EOF
} >"$outdir/permissions.xml"

# ---- sign both documents with the permissions CA ----------------------------------------
for doc in governance permissions; do
  openssl smime -sign -text -in "$outdir/$doc.xml" -out "$outdir/$doc.p7s" \
    -signer "$outdir/permissions_ca.pem" -inkey "$outdir/private/permissions_ca_key.pem"
  openssl smime -verify -in "$outdir/$doc.p7s" -CAfile "$outdir/permissions_ca.pem" \
    -out /dev/null 2>/dev/null ||
    { echo "make-pki: signature of $doc.p7s does not verify" >&2; exit 1; }
done
for name in "${participants[@]}"; do
  openssl verify -CAfile "$outdir/identity_ca.pem" "$outdir/$name/cert.pem" >/dev/null ||
    { echo "make-pki: certificate of $name does not verify" >&2; exit 1; }
done

# Public material readable by the processes that use it; keys stay owner-only.
chmod 755 "$outdir"
chmod 644 "$outdir"/*.pem "$outdir"/*.xml "$outdir"/*.p7s
for name in "${participants[@]}"; do
  chmod 755 "$outdir/$name"
  chmod 644 "$outdir/$name/cert.pem"
done
echo "make-pki: PKI for ${participants[*]} in $outdir"
