#!/usr/bin/env bash
# deps.sh — installs the Debian 12 packages symray needs, only those missing.
# Used by run.sh, test.sh and (the same list) the Dockerfile's build stage.
set -euo pipefail
BUILD_PACKAGES="build-essential cmake pkg-config libjansson-dev libpng-dev libmicrohttpd-dev libwebp-dev"
# xplanet ships the Yale Bright Star Catalogue used by sky.kind "bsc".
DATA_PACKAGES="xplanet"
# python3: the CLI tests (ctest -L unit, which the Dockerfile's build stage
# runs too) read trace JSON and PNG pixels with it.
CHECK_PACKAGES="python3"
missing=()
for p in $BUILD_PACKAGES $DATA_PACKAGES $CHECK_PACKAGES ${EXTRA_PACKAGES:-}; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "deps: installing ${missing[*]}" >&2
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
