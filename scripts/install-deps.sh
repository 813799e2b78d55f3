#!/usr/bin/env bash
# Installs the Debian 12 packages ptp needs (only the missing ones). Run as root (or with sudo).
set -euo pipefail
pkgs=(build-essential cmake pkg-config git libsystemc-dev libglm-dev libopenmesh-dev catch2
      nlohmann-json3-dev libcli11-dev libpng-dev libssl-dev libembree-dev gnuplot-nox libcgal-dev verilator)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
  echo "install-deps: installing ${missing[*]}"
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi
