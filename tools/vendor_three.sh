#!/usr/bin/env bash
# Fetch three.js (the 3D viewer's drawing library, walk.html and leg.html) from the npm registry into
# cosim/figures/vendor/three/ (git-ignored): `npm pack` of one pinned version, nothing from a CDN.
# The viewer inlines build/three.core.js, build/three.module.js and OrbitControls.js into each page.
set -euo pipefail
cd "$(dirname "$0")/.."

THREE_VERSION="${THREE_VERSION:-0.187.0}"
DEST=cosim/figures/vendor/three
say() { printf 'vendor: %s\n' "$*"; }

if [ -f "$DEST/package.json" ] && grep -q "\"version\": \"${THREE_VERSION}\"" "$DEST/package.json"; then
  exit 0
fi
if ! command -v npm >/dev/null 2>&1; then
  say "npm (Node.js) is needed to fetch three@${THREE_VERSION} for the 3D viewer; install it (apt-get install npm), then run 'make setup' again" >&2
  exit 1
fi
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
say "fetching three@${THREE_VERSION} from the npm registry (npm pack)"
(cd "$tmp" && npm pack --silent "three@${THREE_VERSION}" >/dev/null && tar xzf "three-${THREE_VERSION}.tgz")
rm -rf "$DEST.partial"
mkdir -p "$DEST.partial"
cp "$tmp/package/package.json" "$tmp/package/LICENSE" "$tmp/package/build/three.core.js" \
   "$tmp/package/build/three.module.js" "$tmp/package/examples/jsm/controls/OrbitControls.js" "$DEST.partial/"
rm -rf "$DEST"
mv "$DEST.partial" "$DEST"
say "three@${THREE_VERSION} in $DEST"
