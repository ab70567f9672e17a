#!/usr/bin/env bash
# Writes a throwaway certificate authority, a server certificate for
# localhost / 127.0.0.1 and client certificates into DIR, for trying TLS
# and mutual TLS on one machine (the tests use it too). Never use these
# keys beyond a development machine: make real ones with your own CA.
#
# Usage: scripts/make_dev_certs.sh DIR [NAME:ROLE ...]
#   NAME:ROLE  a client certificate DIR/NAME.pem (key DIR/NAME.key) with
#              CN=NAME and O=ROLE (robot, policy_server or admin); default:
#              arm-1:robot arm-2:robot policy-server:policy_server admin:admin
set -euo pipefail
dir=${1:?usage: make_dev_certs.sh DIR [NAME:ROLE ...]}
shift
clients=("$@")
[ ${#clients[@]} -gt 0 ] || clients=(arm-1:robot arm-2:robot policy-server:policy_server admin:admin)
mkdir -p "$dir"
cd "$dir"
umask 077
key() { openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out "$1" 2>/dev/null; }
serial() { echo "0x$(openssl rand -hex 16)"; }

key ca.key
openssl req -x509 -new -key ca.key -out ca.pem -days 30 -subj "/CN=actioncache-dev-ca" 2>/dev/null

sign() {  # sign NAME SUBJECT EXTENSIONS
  key "$1.key"
  openssl req -new -key "$1.key" -out "$1.csr" -subj "$2" 2>/dev/null
  openssl x509 -req -in "$1.csr" -CA ca.pem -CAkey ca.key -set_serial "$(serial)" \
    -days 30 -out "$1.pem" -extfile <(printf '%b' "$3") 2>/dev/null
  rm -f "$1.csr"
}

sign server "/CN=localhost" \
  "subjectAltName=DNS:localhost,IP:127.0.0.1\nextendedKeyUsage=serverAuth\n"
for c in "${clients[@]}"; do
  sign "${c%%:*}" "/O=${c#*:}/CN=${c%%:*}" "extendedKeyUsage=clientAuth\n"
done
chmod 644 ./*.pem
echo "certificates in $dir: ca.pem, server.pem/.key, ${clients[*]%%:*}"
