#!/usr/bin/env bash
# Makes (or brings up to date) the files DDS Security needs to run the lab with Fast DDS's
# builtin plugins (PKI-DH authentication, Access-Permissions, AES-GCM-GMAC): a lab CA, a
# signed governance document, and per identity a key, a certificate and signed permissions.
#
# usage: deploy/security/make-lab-pki.sh DIR [--identity NAME]... [--rotate NAME]...
#          [--days N] [--control-protection sign|encrypt|none] [--domain-range MIN-MAX]
#          [--ca-name TEXT]
#
#   --identity NAME   make only these identities (repeatable); default: every lab service
#                     and the operator (all known roles except lab-console)
#   --rotate NAME     new key and certificate, re-signed permissions, for NAME only
#                     (repeatable); without --identity nothing but NAME is looked at
#   --days N          life of new certificates and permissions, 1..3650 (default 365)
#   --control-protection sign|encrypt|none
#                     protection of the control topics' submessages (default sign)
#   --domain-range MIN-MAX   DDS domains the documents cover (default 0-232)
#   --ca-name TEXT    common name of a new lab CA (default "AVF Lab CA"); an existing CA
#                     is never replaced
#
# Known roles (the table in this script says what each may publish and subscribe):
# robot-driver fixture-controller path-server myo-bridge intent-estimator experiment-logger
# sim-operator operator lab-console
#
# DIR/ca/ca.key, DIR/ca/ca.pem          the lab CA (ECDSA P-256)
# DIR/identity_ca.pem, permissions_ca.pem  copies of ca.pem for the two plugin properties
# DIR/governance.xml, governance.p7s
# DIR/NAME/key.pem, cert.pem, permissions.xml, permissions.p7s
#
# Running it again with the same arguments changes no file. The documents follow the
# arguments of the latest run, so pass the same --domain-range and --control-protection.
set -euo pipefail
# The topic lists below are fnmatch patterns ('*', 'avf/questionnaire*') that must reach the
# XML as written, never be expanded against file names.
set -o noglob
umask 022

prog=make-lab-pki
say() { echo "$prog: $*" >&2; }
die() { say "$*"; exit 1; }
usage_error() { say "$*"; say "see $0 --help"; exit 2; }

# ---------------------------------------------------------------------------------------
# Who may publish and subscribe what: the one place that says it.
#
# Least privilege: each identity may publish only what its program writes and read only
# what it needs, and every permissions document ends in DENY. A program that is not part of
# the lab, or a lab program started with the wrong identity, then cannot command the robot
# or the fixture, forge a subject's EMG, or stop a session: the other participants refuse
# its writers at discovery. Only the experiment logger and the people's console read
# everything (they record and display the session).
# ---------------------------------------------------------------------------------------
known_roles=(robot-driver fixture-controller path-server myo-bridge intent-estimator
             experiment-logger sim-operator operator lab-console)
# lab-console is a later service: made only when asked for by name.
default_roles=(robot-driver fixture-controller path-server myo-bridge intent-estimator
               experiment-logger sim-operator operator)
declare -A publish subscribe

publish[robot-driver]="avf/robot_state avf/force_budget avf/heartbeat avf/diagnostic
  avf/command_reply"
subscribe[robot-driver]="avf/fixture_command avf/sim/hand_wrench avf/pedal avf/session_command"

publish[fixture-controller]="avf/fixture_command avf/fixture_state avf/fixture_parameters
  avf/command_reply avf/heartbeat avf/diagnostic"
subscribe[fixture-controller]="avf/robot_state avf/activation avf/fixture_parameters
  avf/force_budget avf/path avf/session_command"

publish[path-server]="avf/path avf/path_library avf/command_reply avf/heartbeat avf/diagnostic"
subscribe[path-server]="avf/pedal avf/robot_state avf/session_command"

publish[myo-bridge]="avf/emg_frame avf/emg_device_status avf/heartbeat avf/diagnostic"
subscribe[myo-bridge]="avf/sim/muscle_drive avf/session_command"

publish[intent-estimator]="avf/activation avf/calibration avf/command_reply avf/heartbeat
  avf/diagnostic"
subscribe[intent-estimator]="avf/emg_frame avf/session_command"

publish[experiment-logger]="avf/session_state avf/command_reply avf/heartbeat avf/diagnostic"
subscribe[experiment-logger]="*"

# The simulated surgeon and the simulated lab's operator.
publish[sim-operator]="avf/sim/hand_wrench avf/sim/muscle_drive avf/pedal avf/session_command
  avf/heartbeat avf/diagnostic avf/questionnaire*"
subscribe[sim-operator]="avf/robot_state avf/calibration avf/command_reply avf/session_state
  avf/fixture_state avf/heartbeat"

# vfctl and the lab console: the people running the lab.
publish[operator]="avf/session_command avf/fixture_parameters avf/pedal avf/questionnaire*
  avf/heartbeat avf/diagnostic"
subscribe[operator]="*"

publish[lab-console]=${publish[operator]}
subscribe[lab-console]=${subscribe[operator]}

# Governance classes, in the order of the topic rules (the first matching rule applies).
# Control topics move the robot: their submessages are authenticated (--control-protection),
# while the payload stays in clear so the control loop pays no decryption.
control_topics="avf/robot_state avf/fixture_command avf/sim/hand_wrench"
# Subject data (EMG, its derivatives, the session and questionnaire answers) is personal
# data: its payload is encrypted.
subject_topics="avf/emg_frame avf/activation avf/calibration avf/sim/muscle_drive
  avf/session_command avf/command_reply avf/session_state avf/questionnaire*"
# Everything else is signed so nobody can inject it, but readable on the wire for debugging.

org="AVF Lab"

# ---------------------------------------------------------------------------------------
# Arguments
# ---------------------------------------------------------------------------------------
dir=
identities=()
rotations=()
days=365
control_protection=sign
domain_range=0-232
ca_name="AVF Lab CA"
ca_name_given=0

is_known_role() {
  local r
  for r in "${known_roles[@]}"; do [ "$r" = "$1" ] && return 0; done
  return 1
}
check_role() {
  is_known_role "$2" ||
    usage_error "$1 '$2' is not a known role; known roles: ${known_roles[*]}"
}
need_value() { [ "$2" -ge 2 ] || usage_error "$1 needs a value"; }

while [ $# -gt 0 ]; do
  case $1 in
    --identity) need_value "$1" $#; check_role "$1" "$2"; identities+=("$2"); shift 2 ;;
    --rotate) need_value "$1" $#; check_role "$1" "$2"; rotations+=("$2"); shift 2 ;;
    --days) need_value "$1" $#; days=$2; shift 2 ;;
    --control-protection) need_value "$1" $#; control_protection=$2; shift 2 ;;
    --domain-range) need_value "$1" $#; domain_range=$2; shift 2 ;;
    --ca-name) need_value "$1" $#; ca_name=$2; ca_name_given=1; shift 2 ;;
    -h|--help)
      while IFS= read -r line; do
        case $line in '#!'*) ;; '#'*) line=${line#\#}; echo "${line# }" ;; *) break ;; esac
      done < "$0"
      exit 0 ;;
    -*) usage_error "unknown option $1" ;;
    *) [ -z "$dir" ] || usage_error "one directory only (got '$dir' and '$1')"
       dir=$1; shift ;;
  esac
done

[ -n "$dir" ] || usage_error "which directory? (usage: $0 DIR [options])"
if ! [[ $days =~ ^[1-9][0-9]{0,3}$ ]] || [ "$days" -gt 3650 ]; then
  usage_error "--days must be a whole number of days from 1 to 3650 (got '$days')"
fi
case $control_protection in
  sign) control_kind=SIGN ;;
  encrypt) control_kind=ENCRYPT ;;
  none) control_kind=NONE ;;
  *) usage_error "--control-protection is sign, encrypt or none (got '$control_protection')" ;;
esac
# RTPS maps domain ids to UDP ports; 232 is the highest id whose ports still fit.
[[ $domain_range =~ ^([0-9]{1,3})-([0-9]{1,3})$ ]] ||
  usage_error "--domain-range is MIN-MAX, e.g. 0-232 (got '$domain_range')"
domain_min=$((10#${BASH_REMATCH[1]}))
domain_max=$((10#${BASH_REMATCH[2]}))
if [ "$domain_min" -gt "$domain_max" ] || [ "$domain_max" -gt 232 ]; then
  usage_error "--domain-range needs 0 <= MIN <= MAX <= 232 (got '$domain_range')"
fi
[ -n "$ca_name" ] || usage_error "--ca-name must not be empty"
[ "${#ca_name}" -le 64 ] || usage_error "--ca-name is at most 64 characters (X.509 common name)"
[[ ! $ca_name =~ [[:cntrl:]] ]] || usage_error "--ca-name must not hold control characters"

# Which identities this run looks at. Rotating alone must not create identities nobody
# asked for, so --rotate without --identity looks at the rotated ones only.
if [ ${#identities[@]} -eq 0 ] && [ ${#rotations[@]} -eq 0 ]; then
  identities=("${default_roles[@]}")
fi
declare -A wanted rotate
for n in "${rotations[@]}"; do rotate[$n]=1; done
selected=()
for n in "${identities[@]}" "${rotations[@]}"; do
  [ -n "${wanted[$n]:-}" ] && continue
  wanted[$n]=1
  selected+=("$n")
done

# ---------------------------------------------------------------------------------------
# Helpers
# ---------------------------------------------------------------------------------------
if [ -e "$dir" ] && [ ! -d "$dir" ]; then die "$dir exists and is not a directory"; fi
if [ ! -d "$dir" ]; then mkdir -p "$dir" || die "cannot create $dir"; fi

# Everything is made in a private scratch directory first; a run that changes nothing
# leaves DIR untouched, even its directory times.
work=$(mktemp -d)
pending=
trap 'rm -rf "$work"; [ -z "$pending" ] || rm -f "$pending"' EXIT

# Our own OpenSSL configuration: the extensions below are exactly what the certificates get,
# whatever the system's openssl.cnf says.
cat > "$work/openssl.cnf" <<'EOF'
[req]
distinguished_name = req_dn
string_mask = utf8only
[req_dn]
[lab_ca]
basicConstraints = critical, CA:TRUE
# digitalSignature as well: the CA signs the governance and permissions documents itself,
# and S/MIME verification (Fast DDS's included) rejects a signer without it.
keyUsage = critical, digitalSignature, keyCertSign, cRLSign
subjectKeyIdentifier = hash
[lab_identity]
basicConstraints = critical, CA:FALSE
# PKI-DH only signs its handshake with the identity key; the key agreement is ephemeral.
keyUsage = critical, digitalSignature
subjectKeyIdentifier = hash
authorityKeyIdentifier = keyid:always
EOF
export OPENSSL_CONF=$work/openssl.cnf

# Runs openssl; on failure shows what it said and stops.
ossl() {
  if ! openssl "$@" > "$work/openssl.out" 2>&1; then
    cat "$work/openssl.out" >&2
    die "openssl $1 failed"
  fi
}

changed=()
# install_file NEW DEST MODE: put a finished file into place. It is copied next to DEST
# and renamed over it, so an interrupted run never leaves a half-written key, certificate
# or document. The mode is set before the copy so that a key is never readable by others.
install_file() {
  chmod "$3" "$1"
  pending=$2.new-$$
  rm -f "$pending"
  cp "$1" "$pending"
  chmod "$3" "$pending"
  mv -f "$pending" "$2"
  pending=
  rm -f "$1"
  changed+=("$2")
  say "wrote $2"
}
same_content() {
  [ -f "$1" ] && [ -f "$2" ] && [ "$(sha256sum < "$1")" = "$(sha256sum < "$2")" ]
}
# Modes are part of the layout (keys 0600, the rest 0644); put right whatever drifted.
fix_mode() {
  if [ -f "$1" ] && [ "$(stat -c %a "$1")" != "${2#0}" ]; then
    chmod "$2" "$1"
    say "set mode $2 on $1"
  fi
}
new_key() {
  (umask 077; ossl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 \
      -pkeyopt ec_param_enc:named_curve -out "$1")
}
# An -subj value: '/', '+' and '\' are separators or escapes there.
subj_escape() {
  local s=${1//\\/\\\\}
  s=${s//\//\\/}
  printf '%s' "${s//+/\\+}"
}
same_public_key() {
  local a b
  a=$(openssl x509 -in "$1" -noout -pubkey 2>/dev/null) || return 1
  b=$(openssl pkey -in "$2" -pubout 2>/dev/null) || return 1
  [ -n "$a" ] && [ "$a" = "$b" ]
}
iso_utc() { date -u -d "@$1" +%Y-%m-%dT%H:%M:%S; }

# ---------------------------------------------------------------------------------------
# The lab CA. It is never regenerated: every identity and document hangs on it.
# ---------------------------------------------------------------------------------------
ca_dir=$dir/ca
ca_key=$ca_dir/ca.key
ca_pem=$ca_dir/ca.pem
[ -d "$ca_dir" ] || mkdir -m 0755 "$ca_dir"

if [ -e "$ca_key" ] || [ -e "$ca_pem" ]; then
  [ -f "$ca_key" ] || die "$ca_pem has no key ($ca_key is missing); restore it, or move $ca_dir away to start a new lab CA (which re-issues everything)"
  [ -f "$ca_pem" ] || die "$ca_key has no certificate ($ca_pem is missing); restore it, or move $ca_dir away to start a new lab CA (which re-issues everything)"
  same_public_key "$ca_pem" "$ca_key" || die "$ca_key does not belong to $ca_pem"
  openssl x509 -in "$ca_pem" -noout -checkend 0 > /dev/null 2>&1 ||
    die "the lab CA $ca_pem has expired; move $ca_dir away to start a new one (which re-issues everything)"
  if [ $ca_name_given -eq 1 ]; then
    want=$(openssl req -new -key "$ca_key" -utf8 -subj "/O=$org/CN=$(subj_escape "$ca_name")" \
             -noout -subject -nameopt RFC2253,-esc_msb 2>/dev/null || true)
    have=$(openssl x509 -in "$ca_pem" -noout -subject -nameopt RFC2253,-esc_msb)
    [ "$want" = "$have" ] || say "keeping the existing lab CA (${have#subject=}); --ca-name applies to a new CA only"
  fi
else
  new_key "$work/ca.key"
  ossl req -new -x509 -utf8 -key "$work/ca.key" -subj "/O=$org/CN=$(subj_escape "$ca_name")" \
    -days 3650 -sha256 -extensions lab_ca -out "$work/ca.pem"
  install_file "$work/ca.key" "$ca_key" 0600
  install_file "$work/ca.pem" "$ca_pem" 0644
fi
fix_mode "$ca_key" 0600
fix_mode "$ca_pem" 0644

# The plugins take the identity CA and the permissions CA as two properties; here one CA
# is both.
for copy in "$dir/identity_ca.pem" "$dir/permissions_ca.pem"; do
  if ! same_content "$ca_pem" "$copy"; then
    cp "$ca_pem" "$work/ca-copy.pem"
    install_file "$work/ca-copy.pem" "$copy" 0644
  fi
  fix_mode "$copy" 0644
done

# ---------------------------------------------------------------------------------------
# Signed documents
# ---------------------------------------------------------------------------------------
# signature_matches XML P7S: the S/MIME file verifies against the lab CA and carries
# exactly this XML (signing in text mode turns line ends into CRLF).
signature_matches() {
  [ -f "$2" ] || return 1
  openssl smime -verify -text -in "$2" -CAfile "$ca_pem" -out "$work/signed.txt" > /dev/null 2>&1 ||
    return 1
  tr -d '\r' < "$work/signed.txt" > "$work/signed.xml"
  same_content "$work/signed.xml" "$1"
}
# update_document NEW DEST_XML DEST_P7S FORCE: write and sign the document only when its
# content changed, its signature is missing or stale, or FORCE=1. A signature carries its
# signing time, so signing again would change the file even for the same XML.
update_document() {
  local new=$1 xml=$2 p7s=$3 force=$4
  if [ "$force" -eq 0 ] && same_content "$new" "$xml" && signature_matches "$xml" "$p7s"; then
    rm -f "$new"
  else
    if same_content "$new" "$xml"; then rm -f "$new"; else install_file "$new" "$xml" 0644; fi
    # -text: Fast DDS reads the signed part as text/plain MIME content.
    ossl smime -sign -text -md sha256 -in "$xml" -out "$work/doc.p7s" \
      -signer "$ca_pem" -inkey "$ca_key"
    openssl smime -verify -in "$work/doc.p7s" -CAfile "$ca_pem" -out /dev/null > /dev/null 2>&1 ||
      die "the signature just made for $xml does not verify against $ca_pem"
    install_file "$work/doc.p7s" "$p7s" 0644
  fi
  fix_mode "$xml" 0644
  fix_mode "$p7s" 0644
}

xml_head() {
  echo '<?xml version="1.0" encoding="UTF-8"?>'
  echo '<!-- Made by deploy/security/make-lab-pki.sh; edit the script and rerun it, not this file. -->'
  echo "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/$1\">"
}
domains_xml() {
  echo "$1<domains>"
  echo "$1  <id_range><min>$domain_min</min><max>$domain_max</max></id_range>"
  echo "$1</domains>"
}
# topic_rules LIST METADATA_KIND DATA_KIND: one rule per pattern, since a topic_expression
# holds a single fnmatch pattern.
topic_rules() {
  local t
  for t in $1; do
    cat <<EOF
        <topic_rule>
          <topic_expression>$t</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>false</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>$2</metadata_protection_kind>
          <data_protection_kind>$3</data_protection_kind>
        </topic_rule>
EOF
  done
}

# Element order follows the OMG schema: Fast DDS's parser expects exactly that sequence.
{
  xml_head omg_shared_ca_governance.xsd
  echo "  <domain_access_rules>"
  echo "    <domain_rule>"
  domains_xml "      "
  cat <<'EOF'
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>SIGN</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
EOF
  topic_rules "$control_topics" "$control_kind" NONE
  topic_rules "$subject_topics" NONE ENCRYPT
  topic_rules "*" SIGN NONE
  echo "      </topic_access_rules>"
  echo "    </domain_rule>"
  echo "  </domain_access_rules>"
  echo "</dds>"
} > "$work/governance.xml"
update_document "$work/governance.xml" "$dir/governance.xml" "$dir/governance.p7s" 0

# ---------------------------------------------------------------------------------------
# Identities
# ---------------------------------------------------------------------------------------
topics_xml() {
  local t
  echo "        <$1>"
  echo "          <topics>"
  for t in $2; do echo "            <topic>$t</topic>"; done
  echo "          </topics>"
  echo "        </$1>"
}
# permissions_xml NAME NOT_BEFORE NOT_AFTER
permissions_xml() {
  xml_head omg_shared_ca_permissions.xsd
  echo "  <permissions>"
  echo "    <grant name=\"$1_grant\">"
  echo "      <subject_name>CN=$1,O=$org</subject_name>"
  echo "      <validity>"
  echo "        <not_before>$2</not_before>"
  echo "        <not_after>$3</not_after>"
  echo "      </validity>"
  echo "      <allow_rule>"
  domains_xml "        "
  [ -z "${publish[$1]// }" ] || topics_xml publish "${publish[$1]}"
  [ -z "${subscribe[$1]// }" ] || topics_xml subscribe "${subscribe[$1]}"
  echo "      </allow_rule>"
  echo "      <default>DENY</default>"
  echo "    </grant>"
  echo "  </permissions>"
  echo "</dds>"
}
# identity_is_sound NAME: key and certificate belong together, the certificate names NAME,
# was issued by this CA and is valid now. If not, says why in $unsound.
identity_is_sound() {
  local d=$dir/$1 subject
  unsound=
  if [ ! -f "$d/cert.pem" ] && [ ! -f "$d/key.pem" ]; then unsound=new; return 1; fi
  if [ ! -f "$d/key.pem" ]; then unsound="its key is missing"; return 1; fi
  if [ ! -f "$d/cert.pem" ]; then unsound="its certificate is missing"; return 1; fi
  if ! openssl verify -CAfile "$ca_pem" "$d/cert.pem" > /dev/null 2>&1; then
    unsound="the certificate is not valid now or not from this CA"; return 1
  fi
  subject=$(openssl x509 -in "$d/cert.pem" -noout -subject -nameopt RFC2253 2>/dev/null) || subject=
  if [ "$subject" != "subject=CN=$1,O=$org" ]; then
    unsound="the certificate names ${subject#subject=}"; return 1
  fi
  if ! same_public_key "$d/cert.pem" "$d/key.pem"; then
    unsound="the key does not match the certificate"; return 1
  fi
}

now=$(date -u +%s)
summary=()
for name in "${selected[@]}" ; do
  id_dir=$dir/$name
  [ -d "$id_dir" ] || mkdir -m 0755 "$id_dir"
  if [ -n "${rotate[$name]:-}" ]; then
    if [ -e "$id_dir/cert.pem" ] || [ -e "$id_dir/key.pem" ]; then status=rotated; else status=created; fi
  elif identity_is_sound "$name"; then
    status=kept
  else
    status=created
    if [ "$unsound" != new ]; then
      say "$name: $unsound; making a new key and certificate"
    fi
  fi

  if [ $status != kept ]; then
    openssl x509 -in "$ca_pem" -noout -checkend $((days * 86400)) > /dev/null 2>&1 ||
      say "warning: the lab CA expires before $name's new certificate does; the certificate stops working with it"
    new_key "$work/key.pem"
    ossl req -new -x509 -utf8 -key "$work/key.pem" -CA "$ca_pem" -CAkey "$ca_key" \
      -subj "/O=$org/CN=$name" -days "$days" -sha256 -extensions lab_identity -out "$work/cert.pem"
    install_file "$work/key.pem" "$id_dir/key.pem" 0600
    install_file "$work/cert.pem" "$id_dir/cert.pem" 0644
  fi
  fix_mode "$id_dir/key.pem" 0600
  fix_mode "$id_dir/cert.pem" 0644

  # The permissions' validity is fixed when the identity is made: reruns keep the dates, so
  # an unchanged lab gives unchanged files.
  not_before="" not_after=""
  if [ $status = kept ] && [ -f "$id_dir/permissions.xml" ]; then
    old=$(< "$id_dir/permissions.xml")
    stamp='([0-9]{4}-[0-9]{2}-[0-9]{2}T[0-9]{2}:[0-9]{2}:[0-9]{2})'
    [[ $old =~ \<not_before\>$stamp\</not_before\> ]] && not_before=${BASH_REMATCH[1]}
    [[ $old =~ \<not_after\>$stamp\</not_after\> ]] && not_after=${BASH_REMATCH[1]}
    if [ -n "$not_after" ] && [ "$(date -u -d "${not_after}Z" +%s 2>/dev/null || echo 0)" -le "$now" ]; then
      say "$name: its permissions expired on $not_after; granting them anew from now"
      not_before="" not_after=""
    fi
  fi
  if [ -z "$not_before" ] || [ -z "$not_after" ]; then
    not_before=$(iso_utc "$now")
    not_after=$(iso_utc $((now + days * 86400)))
  fi
  permissions_xml "$name" "$not_before" "$not_after" > "$work/permissions.xml"
  force=0; [ $status = kept ] || force=1
  update_document "$work/permissions.xml" "$id_dir/permissions.xml" "$id_dir/permissions.p7s" $force

  expires=$(openssl x509 -in "$id_dir/cert.pem" -noout -enddate -dateopt iso_8601)
  expires=${expires#notAfter=}
  summary+=("$(printf '%-20s %s  %s' "$name" "${expires/ /T}" "$status")")
  if [ $status = kept ] && ! openssl x509 -in "$id_dir/cert.pem" -noout -checkend $((14 * 86400)) > /dev/null 2>&1; then
    say "$name: the certificate expires within 14 days; renew it with --rotate $name"
  fi
done

if [ ${#changed[@]} -eq 0 ]; then say "nothing changed in $dir"; else say "${#changed[@]} files written in $dir"; fi
[ ${#summary[@]} -eq 0 ] || printf '%s\n' "${summary[@]}"
