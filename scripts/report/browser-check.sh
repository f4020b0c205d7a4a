#!/usr/bin/env bash
# Opens an nrlab report in headless Chromium and checks it the way a reader would see it:
# fails when the page logs anything to the console (script errors, images that did not load)
# or when the page's own image check does not report every image loaded; saves a screenshot.
#
# Usage: scripts/report/browser-check.sh REPORT/index.html SCREENSHOT.png [WIDTH HEIGHT]
# Needs Debian's `chromium` (scripts/install-deps.sh installs it). Exit 0 when the page is fine.
set -euo pipefail
if [[ $# -lt 2 ]]; then
  echo "usage: $0 REPORT/index.html SCREENSHOT.png [WIDTH HEIGHT]" >&2
  exit 2
fi
page=$(realpath "$1")
shot=$(realpath -m "$2")
width=${3:-1300}
height=${4:-2400}
[[ -f "$page" ]] || { echo "browser-check: $page: no such file" >&2; exit 2; }
browser=$(command -v chromium || command -v chromium-browser || true)
[[ -n "$browser" ]] || { echo "browser-check: chromium is not installed (scripts/install-deps.sh)" >&2; exit 2; }

profile=$(mktemp -d)
trap 'rm -rf "$profile"' EXIT
flags=(--headless --no-sandbox --disable-gpu --disable-background-networking
       --disable-component-update --disable-sync --no-first-run --user-data-dir="$profile"
       --virtual-time-budget=10000 --window-size="$width,$height")

# 1. The DOM after the load event, with the browser's console on stderr.
dom=$(timeout 120 "$browser" "${flags[@]}" --enable-logging=stderr --v=0 --dump-dom \
      "file://$page" 2>"$profile/console.log") || { echo "browser-check: chromium failed" >&2; cat "$profile/console.log" >&2; exit 1; }
status=0
if grep -q 'CONSOLE' "$profile/console.log"; then
  echo "browser-check: the page logged to the console:" >&2
  grep 'CONSOLE' "$profile/console.log" >&2
  status=1
fi
marker=$(grep -o 'data-images="[^"]*"' <<<"$dom" | head -1 || true)
count=$(grep -o 'data-image-count="[0-9]*"' <<<"$dom" | head -1 | grep -o '[0-9]*' || true)
if [[ "$marker" != 'data-images="ok"' ]]; then
  echo "browser-check: image check says ${marker:-nothing} (expected data-images=\"ok\")" >&2
  status=1
fi

# 2. A screenshot of the first screens.
timeout 120 "$browser" "${flags[@]}" --screenshot="$shot" "file://$page" >/dev/null 2>&1 ||
  { echo "browser-check: screenshot failed" >&2; status=1; }
[[ -s "$shot" ]] || { echo "browser-check: no screenshot written" >&2; status=1; }
if [[ $status -eq 0 ]]; then
  echo "browser-check: ok: ${count:-?} images loaded, no console messages; screenshot $shot"
fi
exit $status
