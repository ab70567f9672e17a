#!/usr/bin/env bash
# Installs every Debian package the build, tests and demo need.
# Idempotent and non-interactive; run as root (or through sudo).
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git ca-certificates
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
  libabsl-dev libspdlog-dev libfmt-dev libsqlite3-dev sqlite3
  libgtest-dev
  libcpp-httplib-dev zlib1g-dev libssl-dev prometheus-cpp-dev
  libtorch-dev libopenblas0-pthread python3-torch libjpeg62-turbo-dev
  libsentencepiece-dev sentencepiece python3-sentencepiece
  python3 python3-grpcio python3-protobuf python3-numpy python3-pil python3-pytest
  docker-compose prometheus
)

# kubectl renders deploy/ offline; a kubectl from elsewhere will do.
command -v kubectl >/dev/null || PACKAGES+=(kubernetes-client)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all packages present"
  exit 0
fi
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO=sudo
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
