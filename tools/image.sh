#!/usr/bin/env bash
# Build the agsim container image (docker/Dockerfile) and optionally run `make test` inside it.
#   tools/image.sh            # `make image`: the runtime image `agsim` (prints its size)
#   tools/image.sh test       # `make image-test`: the image, then the `test` stage (runs `make test`)
# Engine: docker when a docker engine answers, podman otherwise (installed from Debian when missing).
# Base: $AGSIM_BASE (default debian:12); when no registry serves it, it is made here with
# `debootstrap --variant=minbase bookworm` and `podman/docker import`.
# pip in the build trusts the host's CA bundle, passed in as the build secret `ca`.
# Each stage is built and timed in turn (base, apt layer, setup, tests); logs go to out/image/.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
MODE="${1:-build}"
case "$MODE" in build|test) ;; *) echo "usage: $0 [build|test]" >&2; exit 2 ;; esac
IMAGE="${AGSIM_IMAGE:-agsim}"
BASE="${AGSIM_BASE:-debian:12}"
MIRROR="${AGSIM_DEBIAN_MIRROR:-http://deb.debian.org/debian}"
LOGS="$ROOT/out/image"
mkdir -p "$LOGS"
say() { printf '[image] %s\n' "$*"; }
SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
need_debian_pkg() {  # command package: install the package from Debian when the command is missing
  command -v "$1" >/dev/null 2>&1 && return 0
  say "installing Debian package $2 (needed by make image, not by make test)"
  $SUDO apt-get update -q >/dev/null
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "$2" >/dev/null
}

# 1. engine -------------------------------------------------------------------------------
if [ -n "${AGSIM_ENGINE:-}" ]; then
  ENGINE="$AGSIM_ENGINE"
elif command -v docker >/dev/null 2>&1 && timeout 20 docker info >/dev/null 2>&1; then
  ENGINE=docker
else
  need_debian_pkg podman podman
  ENGINE=podman
fi
BUILD_ARGS=()
if [ "$ENGINE" = podman ]; then
  # chroot isolation: RUN steps need no OCI runtime (crun cannot set RLIMIT_NOFILE on some hosts)
  BUILD_ARGS+=(--isolation="${AGSIM_PODMAN_ISOLATION:-chroot}" --network=host)
else
  export DOCKER_BUILDKIT=1  # RUN --mount (secret, cache) needs BuildKit
fi
CA="${AGSIM_CA_BUNDLE:-${PIP_CERT:-${SSL_CERT_FILE:-/etc/ssl/certs/ca-certificates.crt}}}"
if [ -f "$CA" ]; then
  BUILD_ARGS+=(--secret "id=ca,src=$CA")
else
  say "no CA bundle at $CA: pip in the build uses the image's own certificates"
fi
say "engine: $ENGINE ($($ENGINE --version 2>/dev/null | head -1))"

elapsed() { printf '%d:%02d' $(($1 / 60)) $(($1 % 60)); }
TIMES=()

# 2. base image ---------------------------------------------------------------------------
t0=$SECONDS
if $ENGINE image inspect "$BASE" >/dev/null 2>&1; then
  say "base $BASE: present"
elif timeout "${AGSIM_PULL_TIMEOUT:-90}" $ENGINE pull -q "$BASE" >"$LOGS/pull.log" 2>&1; then
  say "base $BASE: pulled"
elif [ "$BASE" = debian:12 ]; then
  say "no registry serves $BASE: making it with debootstrap --variant=minbase bookworm from $MIRROR"
  need_debian_pkg debootstrap debootstrap
  ROOTFS="$(mktemp -d /tmp/agsim-rootfs.XXXXXX)"
  trap '$SUDO rm -rf "$ROOTFS"' EXIT
  $SUDO debootstrap --variant=minbase bookworm "$ROOTFS" "$MIRROR" >"$LOGS/debootstrap.log" 2>&1 \
    || { tail -20 "$LOGS/debootstrap.log"; exit 1; }
  # the sources of Debian's own debian:12 image (with updates and security); no host leftovers
  $SUDO rm -f "$ROOTFS/etc/apt/sources.list" "$ROOTFS/etc/hostname"
  $SUDO tee "$ROOTFS/etc/apt/sources.list.d/debian.sources" >/dev/null <<EOF
Types: deb
URIs: $MIRROR
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: ${MIRROR%/debian}/debian-security
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
  $SUDO rm -rf "$ROOTFS"/var/cache/apt/archives/*.deb "$ROOTFS"/var/lib/apt/lists/*
  $SUDO tar -C "$ROOTFS" -c . | $ENGINE import \
    --change 'ENV PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin' \
    --change 'CMD ["bash"]' - "$BASE" >"$LOGS/import.log" 2>&1
  $SUDO rm -rf "$ROOTFS"; trap - EXIT
  say "base $BASE: made"
else
  echo "[image] base $BASE is neither present nor pullable (see $LOGS/pull.log)" >&2; exit 1
fi
TIMES+=("base $(elapsed $((SECONDS - t0)))")

# 3. stages: apt layer (deps), setup (runtime = the image), tests (test) -------------------
build_stage() {  # stage tag label
  local t=$SECONDS log="$LOGS/$1.log"
  say "building stage '$1' -> $2 (log: ${log#"$ROOT"/})"
  if ! $ENGINE build "${BUILD_ARGS[@]}" --build-arg "BASE=$BASE" -f docker/Dockerfile \
      --target "$1" -t "$2" . >"$log" 2>&1; then
    tail -60 "$log"
    say "stage '$1' FAILED after $(elapsed $((SECONDS - t))) (full log: ${log#"$ROOT"/})"
    say "times (m:ss): ${TIMES[*]}"
    exit 1
  fi
  TIMES+=("$3 $(elapsed $((SECONDS - t)))")
}
build_stage deps "$IMAGE:deps" "apt"
build_stage runtime "$IMAGE" "setup"
if [ "$MODE" = test ]; then
  build_stage test "$IMAGE:test" "tests"
  grep -E '^[0-9]+ passed, [0-9]+ failed' "$LOGS/test.log" | tail -1 || true
fi

# 4. size and timings ---------------------------------------------------------------------
size="$($ENGINE image inspect "$IMAGE" --format '{{.Size}}')"
say "image $IMAGE: $(awk -v s="$size" 'BEGIN { printf "%.2f GB (%d MB)", s / 1e9, s / 1e6 }')"
say "times (m:ss): ${TIMES[*]}; total $(elapsed "$SECONDS")"
