#!/usr/bin/env bash
# Refreshes the vendored three.js from npm: `viewer/three/refresh.sh [VERSION]` (the pinned 0.187.0 by default).
set -euo pipefail; cd "$(dirname "$0")"; v="${1:-0.187.0}"; t=$(mktemp -d); (cd "$t" && npm pack -s "three@$v" >/dev/null && tar xzf three-*.tgz); cp "$t"/package/build/three.core.js "$t"/package/build/three.module.js "$t"/package/examples/jsm/controls/OrbitControls.js "$t"/package/LICENSE .; echo "$v" > VERSION; rm -rf "$t"
