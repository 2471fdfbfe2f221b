#!/usr/bin/env bash
# regenopt's HTML reports in a real browser (README "Reports"): builds the
# reports of the bundled studies (`regenopt run` / `schedule`, then
# `regenopt report`), opens each in headless Chromium, saves a screenshot
# and fails if the page logs anything to the console (the reports have no
# scripts, so any console message -- an error, a resource that failed to
# load -- is a fault) or renders blank (fewer than 0.5 % of the
# screenshot's pixels differ from white). Installs Debian's chromium if it
# is missing (as root, or with sudo).
#
# Usage: scripts/report-check.sh [PAGE.html ...]
#   (no arguments: the bundled studies' reports; REGENOPT=path/to/regenopt
#   to test a given build; KEEP=1 keeps the temporary directory with the
#   screenshots)
set -euo pipefail
cd "$(dirname "$0")/.."
export LC_ALL=C

say() { echo "report-check: $*"; }
fail() {
    echo "report-check: FAIL: $*" >&2
    exit 1
}

work=$(mktemp -d /tmp/regenopt-report.XXXXXX)
cleanup() {
    if [ -n "${KEEP:-}" ]; then
        say "kept $work"
    else
        rm -rf "$work"
    fi
}
trap cleanup EXIT

install_chromium() {
    command -v chromium >/dev/null 2>&1 && return
    local sudo=
    if [ "$(id -u)" != 0 ]; then
        command -v sudo >/dev/null 2>&1 || fail "chromium is missing and this is neither root nor has sudo"
        sudo=sudo
    fi
    say "installing chromium"
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends \
        chromium >"$work/apt.log" 2>&1 ||
        { tail -n 20 "$work/apt.log"; fail "apt-get install chromium failed"; }
    command -v chromium >/dev/null 2>&1 || fail "chromium still missing after the install"
}

# Fraction of the PNG's pixels that are not (near) white: a small PNG
# decoder (8-bit RGB/RGBA, non-interlaced, as Chromium writes them).
ink() {
    python3 - "$1" <<'PY'
import struct, sys, zlib
data = open(sys.argv[1], "rb").read()
assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
pos, idat, w = 8, b"", 0
while pos < len(data):
    n, kind = struct.unpack(">I4s", data[pos:pos + 8])
    body = data[pos + 8:pos + 8 + n]
    if kind == b"IHDR":
        w, h, depth, ctype, _, _, interlace = struct.unpack(">IIBBBBB", body)
        assert depth == 8 and ctype in (2, 6) and interlace == 0, (depth, ctype, interlace)
        bpp = 3 if ctype == 2 else 4
    elif kind == b"IDAT":
        idat += body
    pos += 12 + n
raw = zlib.decompress(idat)
stride = w * bpp
prev = bytearray(stride)
inked = 0
for y in range(h):
    f = raw[y * (stride + 1)]
    line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
    for i in range(stride):
        a = line[i - bpp] if i >= bpp else 0
        b = prev[i]
        c = prev[i - bpp] if i >= bpp else 0
        if f == 1:
            line[i] = (line[i] + a) & 255
        elif f == 2:
            line[i] = (line[i] + b) & 255
        elif f == 3:
            line[i] = (line[i] + (a + b) // 2) & 255
        elif f == 4:
            p = a + b - c
            pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
            line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
    for x in range(0, stride, bpp):
        if min(line[x], line[x + 1], line[x + 2]) < 235:
            inked += 1
    prev = line
print(f"{inked / (w * h):.6f}")
PY
}

check_page() {
    local page=$1 name png log
    name=$(basename "$(dirname "$page")")-$(basename "$page" .html)
    png="$work/$name.png"
    log="$work/$name.log"
    [ -s "$page" ] || fail "$page: missing or empty"
    timeout 120 chromium --headless --no-sandbox --disable-gpu --hide-scrollbars \
        --user-data-dir="$work/profile-$name" --enable-logging=stderr --v=0 \
        --window-size=1200,1800 --screenshot="$png" "file://$(realpath "$page")" >"$log" 2>&1 ||
        { tail -n 20 "$log"; fail "$page: chromium failed"; }
    if grep -q ':CONSOLE' "$log"; then
        grep ':CONSOLE' "$log" >&2
        fail "$page: the page logged to the console"
    fi
    [ -s "$png" ] || fail "$page: no screenshot"
    local fraction
    fraction=$(ink "$png")
    python3 -c "import sys; sys.exit(0 if float('$fraction') >= 0.005 else 1)" ||
        fail "$page: renders blank (only $fraction of the pixels are not white)"
    say "ok: $page (no console messages, $fraction of the screenshot inked)"
}

install_chromium
command -v python3 >/dev/null 2>&1 || fail "python3 is needed to read the screenshots"

pages=("$@")
if [ ${#pages[@]} -eq 0 ]; then
    regenopt=${REGENOPT:-}
    if [ -z "$regenopt" ]; then
        cargo build --quiet
        regenopt=target/debug/regenopt
    fi
    for study in quickstart pareto-quickstart paper-smooth-highway duty-cycle; do
        "$regenopt" run "studies/$study.toml" --out "$work/$study" --quiet 2>"$work/$study.run.log" ||
            { cat "$work/$study.run.log"; fail "run $study"; }
        "$regenopt" report "$work/$study" 2>>"$work/$study.run.log"
        pages+=("$work/$study/report.html")
    done
    "$regenopt" schedule studies/schedule-smooth-highway.toml --out "$work/schedule-smooth-highway" \
        >/dev/null 2>"$work/schedule.log" || { cat "$work/schedule.log"; fail "schedule"; }
    "$regenopt" report "$work/schedule-smooth-highway" 2>>"$work/schedule.log"
    pages+=("$work/schedule-smooth-highway/report.html")
fi
for page in "${pages[@]}"; do
    check_page "$page"
done
say "passed: ${#pages[@]} page(s)"
