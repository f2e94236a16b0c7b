#!/bin/sh
# DDS-Security material for dancerl (Fast DDS builtin plugins PKI-DH, Access-Permissions,
# AES-GCM-GMAC), made with openssl alone:
#
#   make-certs.sh [--out DIR] [--roles learner,evaluator,actor,...] [--domains MIN-MAX] [--days N]
#
# DIR (default ./certs) gets
#   identity_ca.pem        the identity CA: signs every participant's certificate
#   permissions_ca.pem     the permissions CA: signs the governance and permissions documents
#   governance.xml/.p7s    authentication and encryption required on the dancerl domains
#   ROLE/cert.pem key.pem  the role's identity (ECDSA prime256v1, CN=dancerl ROLE)
#   ROLE/permissions.xml/.p7s  what ROLE may publish and subscribe to (everything else denied)
#   ca/                    the two CA private keys: keep them off the hosts
#
# `dancerl <role> --secure DIR` reads the three shared files and DIR/ROLE/ (see docs/operations.md,
# "Security"). A role name is a kind (learner, actor, evaluator, monitor, launch) with an
# optional suffix: `--roles actor-host2` makes a second actor identity with the actor's
# permissions (run it as `dancerl actor --secure DIR --identity actor-host2`). Running the
# script again on the same DIR keeps the CAs and (re)makes only the roles given, so
# identities for new hosts can be added later.
set -eu

out=certs
roles="learner,evaluator,actor,monitor,launch"
domains="0-232"
days=3650

usage() {
  sed -n '2,21p' "$0" | sed 's/^# \{0,1\}//'
  exit "$1"
}
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out="$2"; shift 2 ;;
    --roles) roles="$2"; shift 2 ;;
    --domains) domains="$2"; shift 2 ;;
    --days) days="$2"; shift 2 ;;
    -h|--help) usage 0 ;;
    *) echo "make-certs.sh: unknown option $1" >&2; usage 2 >&2 ;;
  esac
done
command -v openssl >/dev/null 2>&1 || { echo "make-certs.sh: openssl is not installed" >&2; exit 1; }
domain_min=${domains%-*}
domain_max=${domains#*-}
case "$domain_min$domain_max" in
  ''|*[!0-9]*) echo "make-certs.sh: --domains wants MIN-MAX, e.g. 0-232" >&2; exit 2 ;;
esac

# The topics of idl/wire/wire.hpp.
t_catalog=dancerl/catalog
t_weights=dancerl/weights
t_progress=dancerl/progress
t_trajectories=dancerl/trajectories
t_iterations=dancerl/iterations
t_status=dancerl/status
# The imitation policy's job (idl/wire/policy_wire.hpp).
t_motions=dancerl/motions
t_policy_weights=dancerl/policy_weights
t_policy_progress=dancerl/policy_progress
t_rollouts=dancerl/rollouts
t_policy="$t_motions $t_policy_weights $t_policy_progress $t_rollouts"
t_all="$t_catalog $t_weights $t_progress $t_trajectories $t_iterations $t_status $t_policy"

# What each kind of role publishes and subscribes to; every other topic is denied.
publishes() {
  case "$1" in
    learner) echo "$t_catalog $t_weights $t_progress $t_iterations $t_status $t_motions $t_policy_weights $t_policy_progress" ;;
    actor) echo "$t_trajectories $t_status $t_rollouts" ;;
    evaluator|monitor|launch) echo "$t_status" ;;
  esac
}
subscribes() {
  case "$1" in
    learner) echo "$t_trajectories $t_status $t_rollouts" ;;
    actor) echo "$t_catalog $t_weights $t_progress $t_status $t_motions $t_policy_weights $t_policy_progress" ;;
    evaluator|monitor) echo "$t_all" ;;
    launch) echo "$t_iterations $t_status" ;;
  esac
}

case "$days" in
  ''|*[!0-9]*) echo "make-certs.sh: --days wants a number of days" >&2; exit 2 ;;
esac
for role in $(echo "$roles" | tr ',' ' '); do
  if [ -z "$(publishes "${role%%-*}")" ]; then
    echo "make-certs.sh: unknown role '$role' (a role is learner, actor, evaluator, monitor or launch, optionally with -SUFFIX)" >&2
    exit 2
  fi
done

mkdir -p "$out/ca"
chmod 700 "$out/ca"
umask 077
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# A self-signed ECDSA CA, kept if it already exists.
make_ca() {  # name, common name
  if [ -f "$out/ca/$1.key" ] && [ -f "$out/$1.pem" ]; then
    echo "make-certs.sh: keeping the existing $1 ($out/$1.pem)"
    return
  fi
  openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:prime256v1 -out "$out/ca/$1.key" 2>/dev/null
  openssl req -x509 -new -sha256 -days "$days" -key "$out/ca/$1.key" -out "$out/$1.pem" \
    -subj "/O=dancerl/CN=$2" \
    -addext "basicConstraints=critical,CA:TRUE" \
    -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature"
  chmod 644 "$out/$1.pem"
}
make_ca identity_ca "dancerl identity CA"
make_ca permissions_ca "dancerl permissions CA"

sign() {  # xml in, p7s out: S/MIME signed by the permissions CA, as Fast DDS reads it
  openssl smime -sign -text -in "$1" -out "$2" \
    -signer "$out/permissions_ca.pem" -inkey "$out/ca/permissions_ca.key"
  chmod 644 "$1" "$2"
}

# Governance: only authenticated participants join; discovery, liveliness and every
# RTPS message are encrypted, and every topic is under read and write access control.
cat > "$out/governance.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170801/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id_range><min>$domain_min</min><max>$domain_max</max></id_range>
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>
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
sign "$out/governance.xml" "$out/governance.p7s"

topics_xml() {
  for t in $1; do printf '            <topic>%s</topic>\n' "$t"; done
}

# A day of slack for hosts whose clocks are behind.
now=$(date -u -d "-1 day" +%Y-%m-%dT%H:%M:%S)
until=$(date -u -d "+$days days" +%Y-%m-%dT%H:%M:%S)
made=""
for role in $(echo "$roles" | tr ',' ' '); do
  kind=${role%%-*}
  dir="$out/$role"
  mkdir -p "$dir"
  chmod 755 "$dir"
  openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:prime256v1 -out "$dir/key.pem" 2>/dev/null
  openssl req -new -sha256 -key "$dir/key.pem" -subj "/O=dancerl/CN=dancerl $role" -out "$tmp/$role.csr"
  printf 'basicConstraints=critical,CA:FALSE\nkeyUsage=critical,digitalSignature,keyAgreement\n' > "$tmp/ext"
  openssl x509 -req -sha256 -days "$days" -in "$tmp/$role.csr" -CA "$out/identity_ca.pem" \
    -CAkey "$out/ca/identity_ca.key" -set_serial "0x$(openssl rand -hex 16)" \
    -extfile "$tmp/ext" -out "$dir/cert.pem" 2>/dev/null
  chmod 644 "$dir/cert.pem"
  chmod 600 "$dir/key.pem"
  # The grant's subject, exactly as Fast DDS prints the certificate's (RFC 2253).
  subject=$(openssl x509 -in "$dir/cert.pem" -noout -subject -nameopt RFC2253 | sed 's/^subject=//')
  cat > "$dir/permissions.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170801/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="dancerl_$role">
      <subject_name>$subject</subject_name>
      <validity>
        <not_before>$now</not_before>
        <not_after>$until</not_after>
      </validity>
      <allow_rule>
        <domains>
          <id_range><min>$domain_min</min><max>$domain_max</max></id_range>
        </domains>
        <publish>
          <topics>
$(topics_xml "$(publishes "$kind")")
          </topics>
        </publish>
        <subscribe>
          <topics>
$(topics_xml "$(subscribes "$kind")")
          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
  sign "$dir/permissions.xml" "$dir/permissions.p7s"
  made="$made $role"
done
echo "make-certs.sh: $out: identity and permissions CAs, governance (domains $domain_min-$domain_max), roles:$made"
