#!/usr/bin/env bash
# A small certificate authority and the certificates of a vgm deployment (docs/security.md):
# one CA, a server certificate for each daemon (valid for the given host names and addresses),
# and a client certificate per identity (its common name is what the server maps to a user).
#   deploy/make-certs.sh DIR [--hosts "localhost 127.0.0.1"] [--clients "groundd sci rp obs"]
# Writes DIR/ca.pem (and ca.key), DIR/{groundd,roverd,testbed}-server.{pem,key} and
# DIR/<client>.{pem,key}. Keys are 0600. Existing files are kept (run it again to add clients).
set -euo pipefail
dir=${1:?usage: make-certs.sh DIR [--hosts "..."] [--clients "..."]}
shift
hosts="localhost 127.0.0.1"
clients="groundd roverd sci rp obs"
while [ $# -gt 0 ]; do
  case $1 in
    --hosts) hosts=$2; shift 2 ;;
    --clients) clients=$2; shift 2 ;;
    *) echo "make-certs: unknown argument $1" >&2; exit 2 ;;
  esac
done
mkdir -p "$dir"
umask 077
days=825
if [ ! -f "$dir/ca.pem" ]; then
  openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:P-256 -nodes -days 3650 \
    -subj "/CN=vgm deployment CA" -keyout "$dir/ca.key" -out "$dir/ca.pem" \
    -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign" \
    2>/dev/null
fi
san=""
for h in $hosts; do
  if [[ $h =~ ^[0-9.]+$ || $h == *:* ]]; then san+="IP:$h,"; else san+="DNS:$h,"; fi
done
san=${san%,}
issue() {  # name, common name, extended key usage, subjectAltName (may be empty)
  local name=$1 cn=$2 usage=$3 alt=$4
  [ -f "$dir/$name.pem" ] && return 0
  openssl req -new -newkey ec -pkeyopt ec_paramgen_curve:P-256 -nodes -subj "/CN=$cn" \
    -keyout "$dir/$name.key" -out "$dir/$name.csr" 2>/dev/null
  {
    echo "basicConstraints=critical,CA:FALSE"
    echo "keyUsage=critical,digitalSignature"
    echo "extendedKeyUsage=$usage"
    [ -n "$alt" ] && echo "subjectAltName=$alt"
  } >"$dir/$name.ext"
  openssl x509 -req -in "$dir/$name.csr" -CA "$dir/ca.pem" -CAkey "$dir/ca.key" \
    -CAcreateserial -days $days -extfile "$dir/$name.ext" -out "$dir/$name.pem" 2>/dev/null
  rm -f "$dir/$name.csr" "$dir/$name.ext"
}
for server in groundd roverd testbed; do issue "$server-server" "vgm-$server" serverAuth "$san"; done
for client in $clients; do issue "$client" "$client" clientAuth ""; done
chmod 0644 "$dir"/*.pem
echo "make-certs: CA, servers (groundd roverd testbed) and clients ($clients) in $dir"
