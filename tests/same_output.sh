#!/usr/bin/env bash
# Two graspmap binaries, the same files: `tests/same_output.sh OLD_BIN NEW_BIN` runs both on
# the demo (its whole folder: maps, pictures, the single view, the planned table scene), the
# default YCB apple map (65 536 poses × 20 000 points, CPU), `plan` of the demo's table scene
# through the CLI, and the interactive page of one map folder, and compares every file byte
# for byte. JSON files are compared with the keys that time the run left out (timings_s,
# throughput, *_seconds, *_ms); everything else must be the same bytes. Exit 0 when all are.
# A refactor that changes no behaviour passes it (issue 44: the layout).
set -euo pipefail
old=$(realpath "$1")
new=$(realpath "$2")
root=$(cd "$(dirname "$0")/.." && pwd)
apple="$root/../shared/data/ycb/013_apple.ply"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

run() {
  local bin=$1 dir=$2
  mkdir -p "$dir"
  (
    cd "$dir"
    "$bin" demo --out demo --quiet
    "$bin" map "$apple" --sample 20000 --backend cpu --no-render --quiet --out apple-map
    "$bin" plan demo/scene/view.ply --camera file --quiet --out plan
    # The page of one fixed map folder (the old binary's demo apple), so that only the page
    # writer can differ.
    "$bin" view "$work/old/demo/apple" --out page.html
  )
}

run "$old" "$work/old"
run "$new" "$work/new"

python3 - "$work/old" "$work/new" <<'EOF'
import json, os, sys

old, new = sys.argv[1], sys.argv[2]

def strip(v):
    if isinstance(v, dict):
        return {k: strip(x) for k, x in v.items()
                if k not in ("timings_s", "throughput")
                and not k.endswith("_seconds") and not k.endswith("_ms")}
    if isinstance(v, list):
        return [strip(x) for x in v]
    return v

files = sorted(os.path.relpath(os.path.join(d, f), old)
               for d, _, fs in os.walk(old) for f in fs)
newfiles = sorted(os.path.relpath(os.path.join(d, f), new)
                  for d, _, fs in os.walk(new) for f in fs)
bad = [f"only in one run: {f}" for f in sorted(set(files) ^ set(newfiles))]
for f in files:
    a, b = os.path.join(old, f), os.path.join(new, f)
    if not os.path.exists(b):
        continue
    if f.endswith(".json"):
        same = strip(json.load(open(a))) == strip(json.load(open(b)))
    elif f.startswith("demo/") and f.endswith(".html"):
        # The demo's page embeds its map.json, timings and all; the page is compared on
        # one fixed folder (page.html) instead.
        same = True
    else:
        same = open(a, "rb").read() == open(b, "rb").read()
    if not same:
        bad.append(f"differs: {f}")
print(f"{len(files)} files compared")
for line in bad:
    print(line)
sys.exit(1 if bad else 0)
EOF
echo "same output"
