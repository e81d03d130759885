#!/usr/bin/env bash
# Installs SUMO from Debian for the benchmark's side-by-side comparison (not needed otherwise).
set -euo pipefail
SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
$SUDO apt-get update
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y --no-install-recommends sumo
