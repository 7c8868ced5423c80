#!/usr/bin/env bash
# Installs what quamo needs to build and test, when missing: Debian 12 packages (as root) and,
# with --npm, the Node packages of the interop tests and three.js for the live page
# (tools/fetch_web.sh); with --clang, clang and its sanitizer and
# libFuzzer runtimes (libclang-rt-14-dev: ASan/UBSan builds with clang, tools/fuzz.sh). Safe to
# run again; prints what it does.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
pkgs=(build-essential cmake pkg-config curl libzmq3-dev libprotobuf-c-dev protobuf-c-compiler
      liblz4-dev libzstd-dev zlib1g-dev libopenblas-dev libyaml-dev libxml2-dev
      liblo-dev liblo-tools python3 python3-zmq python3-protobuf
      libjpeg62-turbo-dev libpng-dev libavformat-dev libavcodec-dev libswscale-dev libavutil-dev
      libcamera-dev g++ iproute2 libwebsockets-dev libjansson-dev python3-numpy dpkg-dev)
npm=0
for a in "$@"; do
  case "$a" in
    --npm) npm=1 ;;
    --clang) pkgs+=(clang libclang-rt-14-dev) ;;
    *) echo "deps: unknown option '$a' (expected --npm, --clang)" >&2; exit 2 ;;
  esac
done
pkgs+=(chromium) # headless, for tests/test_live_page.sh (the live page, web/); the test skips without it
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# Node may come from another package than Debian's (e.g. a nodejs that bundles npm): ask for
# the commands, not the package names.
command -v node >/dev/null 2>&1 || missing+=(nodejs)
command -v npm >/dev/null 2>&1 || missing+=(npm)
if [ ${#missing[@]} -gt 0 ]; then
  echo "deps: installing ${missing[*]}"
  if [ "$(id -u)" -ne 0 ]; then
    echo "deps: need root to install packages (run as root, or install them: ${missing[*]})" >&2
    exit 1
  fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
if [ "$npm" = 1 ] && [ -f "$here/tests/node/package.json" ]; then
  # every dependency of package.json present, not only the folder (a branch may add one)
  if ! (cd "$here/tests/node" && node -e 'const fs = require("fs");
        for (const d of Object.keys(require("./package.json").dependencies || {}))
          if (!fs.existsSync("node_modules/" + d)) process.exit(1);') 2>/dev/null; then
    echo "deps: npm install in tests/node"
    (cd "$here/tests/node" && npm install --no-audit --no-fund --silent)
  fi
  # three.js for the live page (web/), into ~/.cache/quamo/web (test_live_page skips without it)
  bash "$here/tools/fetch_web.sh" --quiet >/dev/null || echo "deps: three.js not fetched (tools/fetch_web.sh): the live page will not draw"
fi
