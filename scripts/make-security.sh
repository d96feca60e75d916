#!/usr/bin/env bash
# scripts/make-security.sh DIR [--days N]: the DDS Security material of one objrec deployment, with openssl.
#
#   DIR/ca/           identity_ca.{pem,key}, permissions_ca.{pem,key}: the two CAs. Keep DIR/ca off the robots
#                     (only the .pem files travel); the permissions CA signs nothing but governance and permissions.
#   DIR/service/      everything objrec-service needs      --security DIR/service
#   DIR/recognizer/   a recognition client (objrec-recognize, objrec-record, objrec-replay, objrec::Client)
#   DIR/enroller/     an enrolment client (objrec-enroll --service; it may recognise too)
# Each identity folder holds: identity_ca.pem, permissions_ca.pem, cert.pem + key.pem (its identity, signed by
# the identity CA), governance.p7s and permissions.p7s (signed by the permissions CA).
#
# Governance (every domain 0..230, the most Cyclone 0.10.2's parser accepts): only authenticated participants join; discovery and liveliness are
# encrypted; every objrec and ROS topic is read- and write-access controlled; enrolment, catalogue and status
# are encrypted end to end; recognition requests and results (the clouds) have their payload encrypted.
# Permissions: the service may publish and subscribe every objrec topic; a recognizer may send requests and
# read its results, the catalogue and the status, and use the ROS 2 topics; an enroller may do all that and enrol.
#
# Known weakness (Cyclone DDS 0.10.2): a permissions document is accepted when it is signed by ANY certificate
# that the permissions CA issued, not only by the CA itself (fixed upstream in 0.11). So the permissions CA here
# is separate from the identity CA and issues no certificate at all: nobody holds a certificate that could
# sign permissions. Do not reuse it for anything else.
#
# The CAs are created once: a second run over the same DIR keeps them and re-issues the identities (new keys),
# so that an identity can be rotated without re-deploying the CA certificates.
set -euo pipefail

DIR=${1:?usage: scripts/make-security.sh DIR [--days N]}
DAYS=3650
if [ "${2:-}" = "--days" ]; then DAYS=${3:?--days needs a number}; fi
command -v openssl >/dev/null || { echo "make-security.sh: openssl not found (apt-get install openssl)" >&2; exit 2; }

mkdir -p "$DIR/ca"
DIR=$(cd "$DIR" && pwd)
CA="$DIR/ca"
umask 077   # private keys are readable by their owner only

# ---- the two CAs (P-256 keys: Cyclone's auth plugin takes RSA-2048 or EC prime256v1) ------------------------
make_ca() {  # name subject key_usage
  local name=$1 subject=$2 usage=$3
  [ -f "$CA/$name.pem" ] && [ -f "$CA/$name.key" ] && return 0
  openssl ecparam -name prime256v1 -genkey -noout -out "$CA/$name.key" 2>/dev/null
  openssl req -x509 -new -key "$CA/$name.key" -sha256 -days "$DAYS" -subj "$subject" -out "$CA/$name.pem" \
    -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,$usage"
}
make_ca identity_ca "/O=objrec/CN=objrec identity CA" "keyCertSign,cRLSign"
# The permissions CA signs the documents itself (S/MIME): Cyclone's check wants digitalSignature for that.
make_ca permissions_ca "/O=objrec/CN=objrec permissions CA" "keyCertSign,cRLSign,digitalSignature"

NOT_BEFORE=$(date -u +%Y-%m-%dT%H:%M:%S -d '-1 day')
NOT_AFTER=$(date -u +%Y-%m-%dT%H:%M:%S -d "+$DAYS days")

sign() {  # in.xml out.p7s: S/MIME, clear-signed, by the permissions CA itself
  openssl smime -sign -in "$1" -text -out "$2" -signer "$CA/permissions_ca.pem" -inkey "$CA/permissions_ca.key"
}

# ---- governance ---------------------------------------------------------------------------------------------
topic_rule() {  # expression metadata_protection data_protection
  cat <<EOF
        <topic_rule>
          <topic_expression>$1</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>$2</metadata_protection_kind>
          <data_protection_kind>$3</data_protection_kind>
        </topic_rule>
EOF
}
{
  cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>230</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
EOF
  # Enrolment changes the database and the catalogue says what it holds: both protected end to end.
  topic_rule "objrec/enrolment/*" ENCRYPT ENCRYPT
  topic_rule "objrec/catalogue" ENCRYPT ENCRYPT
  topic_rule "objrec/status" ENCRYPT ENCRYPT
  topic_rule "objrec/member" ENCRYPT ENCRYPT
  # Requests and results: the payload (cloud, poses) encrypted once per sample, the submessages only signed,
  # which is what a multi-megabyte sample can afford.
  topic_rule "objrec/request" SIGN ENCRYPT
  topic_rule "objrec/result/*" SIGN ENCRYPT
  topic_rule "objrec/image_result/*" SIGN ENCRYPT
  # The ROS 2 topics (rt/objrec/...) and anything else.
  topic_rule "*" SIGN ENCRYPT
  cat <<EOF
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
} > "$CA/governance.xml"
sign "$CA/governance.xml" "$CA/governance.p7s"

# ---- identities ---------------------------------------------------------------------------------------------
topics_xml() { for t in "$@"; do printf '<topic>%s</topic>' "$t"; done; }
# Partitions: the default one (every topic but the addressed requests), objrec.instance.<service_id>, where
# several instances read their own requests, and objrec.shard.K.of.N.<service_id>, where the instances of a shard
# do (README "Several instances"). Without the element only the default partition is allowed, and an instance
# could not create its request reader.
PARTITIONS_XML='<partitions><partition></partition><partition>objrec.instance.*</partition><partition>objrec.shard.*</partition></partitions>'

make_identity() {  # name "publish topics" "subscribe topics"
  local name=$1 pub=$2 sub=$3 out="$DIR/$1"
  local subject="CN=objrec $name,O=objrec"
  mkdir -p "$out"
  openssl ecparam -name prime256v1 -genkey -noout -out "$out/key.pem" 2>/dev/null
  openssl req -new -key "$out/key.pem" -subj "/O=objrec/CN=objrec $name" -out "$CA/$name.csr"
  openssl x509 -req -in "$CA/$name.csr" -CA "$CA/identity_ca.pem" -CAkey "$CA/identity_ca.key" -CAcreateserial \
    -sha256 -days "$DAYS" -out "$out/cert.pem" 2>/dev/null
  rm -f "$CA/$name.csr"
  # shellcheck disable=SC2086
  cat > "$CA/permissions_$name.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="objrec_$name">
      <subject_name>$subject</subject_name>
      <validity><not_before>$NOT_BEFORE</not_before><not_after>$NOT_AFTER</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>230</max></id_range></domains>
        <publish><topics>$(topics_xml $pub)</topics>$PARTITIONS_XML</publish>
        <subscribe><topics>$(topics_xml $sub)</topics>$PARTITIONS_XML</subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
  sign "$CA/permissions_$name.xml" "$out/permissions.p7s"
  cp "$CA/identity_ca.pem" "$CA/permissions_ca.pem" "$CA/governance.p7s" "$out/"
  chmod 644 "$out"/*.pem "$out"/*.p7s
  chmod 600 "$out/key.pem"
  chmod 755 "$out"
}

ROS_TOPICS="rt/objrec/*"
make_identity service "objrec/* $ROS_TOPICS" "objrec/* $ROS_TOPICS"
make_identity recognizer "objrec/request $ROS_TOPICS" "objrec/result/* objrec/image_result/* objrec/catalogue objrec/status objrec/member $ROS_TOPICS"
make_identity enroller "objrec/request objrec/enrolment/request $ROS_TOPICS" \
  "objrec/result/* objrec/image_result/* objrec/enrolment/reply/* objrec/catalogue objrec/status objrec/member $ROS_TOPICS"
chmod 755 "$DIR"

echo "make-security.sh: $DIR/{service,recognizer,enroller} (CAs in $DIR/ca: keep permissions_ca.key offline)"
