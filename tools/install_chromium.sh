#!/usr/bin/env bash
# Headless Chromium from Debian's packages, to look at the HTML reports as a user would
# (tools/report_screenshots.py). Needs root (or sudo) and the Debian package mirrors.
set -euo pipefail
if command -v chromium >/dev/null 2>&1; then
  echo "chromium already installed: $(chromium --version)"
  exit 0
fi
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends chromium fonts-dejavu-core
chromium --version
