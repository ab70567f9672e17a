#!/usr/bin/env bash
# Installs every Debian package the build, tests, sanitizer and fuzz jobs
# and the demo need. Idempotent and non-interactive; run as root (or
# through sudo).
#   scripts/install_deps.sh            the packages
#   scripts/install_deps.sh --sources  also Debian's source index (deb-src
#                                      of bookworm main), for the TSan job's
#                                      `apt-get source abseil`
set -euo pipefail
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO=sudo
export DEBIAN_FRONTEND=noninteractive

if [ "${1:-}" = "--sources" ]; then
  list=/etc/apt/sources.list.d/actioncache-src.sources
  if [ ! -f "$list" ]; then
    printf '%s\n' "Types: deb-src" "URIs: http://deb.debian.org/debian" \
      "Suites: bookworm" "Components: main" \
      "Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg" |
      $SUDO tee "$list" >/dev/null
    $SUDO apt-get update -q
  fi
  exit 0
fi

PACKAGES=(
  build-essential cmake ninja-build pkg-config git ca-certificates
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
  libabsl-dev libspdlog-dev libfmt-dev libsqlite3-dev sqlite3
  libgtest-dev libfaiss-dev libeigen3-dev
  libcpp-httplib-dev zlib1g-dev libssl-dev prometheus-cpp-dev libgoogle-perftools-dev
  libtorch-dev libopenblas0-pthread python3-torch libjpeg62-turbo-dev
  libsentencepiece-dev sentencepiece python3-sentencepiece
  python3 python3-grpcio python3-protobuf python3-numpy python3-pil python3-pytest
  python3-matplotlib
  docker-compose prometheus
  clang-14 libclang-rt-14-dev llvm-14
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
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
