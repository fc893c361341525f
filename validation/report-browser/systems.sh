#!/usr/bin/env bash
# Checks the page of `fpz systems` (OUT/report.html) in a real browser (headless Chromium,
# Debian package `chromium`), as check.sh does for the run report:
#   * the page loads with the network off and logs no console message of level warning or error;
#   * four panels (#panel-y<y>), each an inline <svg> with three series drawn: the FE line
#     (a path with at least two points), the BPM dots and the DIC circles (each colour at least
#     one point beside its legend sample);
#   * the load–CMOD chart (#load-cmod) and the verdict table (#verdicts, five rows);
#   * a screenshot for a look by eye.
#
#   validation/report-browser/systems.sh [OUT]
#
# Without OUT it runs the hand-computed test of `fpz systems` (tests/systems.rs), which leaves
# its page in target/tmp/systems/numbers/out.
# Exit 0: as above; 1: a mismatch; 2: no chromium (install: apt-get install chromium).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
out="${1:-}"
browser=/usr/bin/chromium
if [[ ! -x "$browser" ]]; then
  echo "systems.sh: $browser not found (Debian: apt-get install chromium)" >&2
  exit 2
fi
if [[ -z "$out" ]]; then
  (cd "$root" && cargo test --release --quiet --test systems the_comparison_matches_the_hand_computation > /dev/null)
  out="$root/target/tmp/systems/numbers/out"
fi
report="$(cd "$out" && pwd)/report.html"
[[ -f "$report" ]] || { echo "systems.sh: no $report" >&2; exit 1; }
shot="$out/report.png"
profile="$(mktemp -d)"
log="$(mktemp)"
flags=(--headless --no-sandbox --disable-gpu --disable-background-networking --no-first-run
       --user-data-dir="$profile" --window-size=1024,3600 --enable-logging=stderr --v=0)
dom="$("$browser" "${flags[@]}" --dump-dom "file://$report" 2> "$log")"
"$browser" "${flags[@]}" --screenshot="$shot" "file://$report" > /dev/null 2>> "$log"
rm -rf "$profile"
echo "report: $report"
echo "screenshot: $shot"
# Console messages are logged as `…:CONSOLE(line)] "text", source: …`.
if grep -q 'CONSOLE' "$log"; then
  echo "systems.sh: FAIL — console messages:" >&2
  grep 'CONSOLE' "$log" >&2
  rm -f "$log"
  exit 1
fi
rm -f "$log"
[[ -s "$shot" ]] || { echo "systems.sh: FAIL — no screenshot" >&2; exit 1; }
python3 "$here/systems_dom.py" <<< "$dom"
