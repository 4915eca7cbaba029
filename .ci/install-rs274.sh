#!/usr/bin/env bash
# Install LinuxCNC's standalone G-code interpreter `rs274` into .cache/rs274/ for the
# differential test (tests/it/rs274.rs).  Idempotent: a second run only checks.
#
# It unpacks the Debian package linuxcnc-uspace (apt-get download + dpkg -x, nothing of
# LinuxCNC is installed system-wide), installs the few runtime libraries the binary
# links against, writes a tool table with tools 1..99, a minimal parameter file and a
# wrapper `.cache/rs274/run IN.ngc OUT.txt`, and prints the wrapper's path.
#
# Usage: bash .ci/install-rs274.sh            (from anywhere inside the repository)
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
dest="$root/.cache/rs274"
pkgroot="$dest/pkg"
bin="$pkgroot/usr/bin/rs274"
libdir="$pkgroot/usr/lib"

fail() {
    echo "install-rs274: $*" >&2
    exit 1
}

mkdir -p "$dest"

apt_updated=0
apt_update_once() {
    if [ "$apt_updated" = 0 ]; then
        apt-get update -qq >/dev/null 2>&1 || fail "apt-get update failed (no Debian registry?)"
        apt_updated=1
    fi
}

# 1. The package itself, unpacked (not installed).
if [ ! -x "$bin" ]; then
    command -v apt-get >/dev/null || fail "apt-get not found: rs274 needs a Debian-like system"
    command -v dpkg >/dev/null || fail "dpkg not found"
    tmp="$(mktemp -d)"
    trap 'rm -rf "$tmp"' EXIT
    # apt-get download runs as _apt where it can: let it write into the folder.
    chmod 777 "$tmp"
    if ! (cd "$tmp" && apt-get download -qq linuxcnc-uspace >/dev/null 2>&1); then
        apt_update_once
        (cd "$tmp" && apt-get download -qq linuxcnc-uspace >/dev/null 2>&1) \
            || fail "apt-get download linuxcnc-uspace failed"
    fi
    deb="$(ls "$tmp"/linuxcnc-uspace_*.deb 2>/dev/null | head -n1)"
    [ -n "$deb" ] || fail "no linuxcnc-uspace .deb was downloaded"
    rm -rf "$pkgroot"
    dpkg -x "$deb" "$pkgroot" || fail "dpkg -x $deb failed"
    [ -x "$bin" ] || fail "the package has no usr/bin/rs274"
fi

# 2. Runtime libraries the binary links against (found with ldd; on Debian 12 only
#    libboost-python1.74.0 is missing from a plain system).
missing() {
    LD_LIBRARY_PATH="$libdir" ldd "$bin" 2>/dev/null | awk '/not found/ {print $1}' | sort -u
}
if [ -n "$(missing)" ]; then
    command -v apt-get >/dev/null || fail "missing libraries: $(missing | tr '\n' ' ')"
    apt_update_once
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libboost-python1.74.0 >/dev/null 2>&1 \
        || fail "apt-get install libboost-python1.74.0 failed"
fi
if [ -n "$(missing)" ]; then
    fail "rs274 still misses libraries: $(missing | tr '\n' ' ')"
fi

# 3. Tool table (rs274 refuses `T2 M6` for a tool it does not know) and parameters.
tbl="$dest/tools.tbl"
if [ ! -f "$tbl" ]; then
    for i in $(seq 1 99); do echo "T$i P$i Z0 D6 ;holecomp test tool $i"; done >"$tbl"
fi
var="$dest/params.var"
if [ ! -f "$var" ]; then
    # 5220 = current coordinate system (1 = G54); all offsets zero.
    printf '5220\t1.000000\n' >"$var"
fi

# 4. Wrapper.  rs274 rewrites its .var file when it ends, so each run uses a private
#    copy: runs may go in parallel and the cached file never changes.
run="$dest/run"
cat >"$run" <<EOF
#!/usr/bin/env bash
# rs274 IN.ngc OUT.txt, written by .ci/install-rs274.sh.  Canonical calls go to OUT.txt,
# errors to stderr with a non-zero exit status.
set -euo pipefail
[ \$# -eq 2 ] || { echo "usage: \$0 IN.ngc OUT.txt" >&2; exit 2; }
work="\$(mktemp -d)"
trap 'rm -rf "\$work"' EXIT
cp "$var" "\$work/params.var"
LD_LIBRARY_PATH="$libdir\${LD_LIBRARY_PATH:+:\$LD_LIBRARY_PATH}" \\
    "$bin" -t "$tbl" -v "\$work/params.var" -g "\$1" "\$2" </dev/null >"\$work/stdout" 2>"\$work/stderr" \\
    || { status=\$?; cat "\$work/stdout" "\$work/stderr" | sed -e 's/^executing//' | grep -v '^\$' >&2 || true; exit \$status; }
EOF
chmod +x "$run"

# 5. Smoke test.
smoke="$(mktemp -d)"
printf 'G21 G90 G0 X1 Y2 Z5\nG98 G81 X3 Y4 R1 Z-2 F100\nG80\nM2\n' >"$smoke/t.ngc"
"$run" "$smoke/t.ngc" "$smoke/out.txt" || fail "smoke run of rs274 failed"
grep -q 'STRAIGHT_FEED(3.0000, 4.0000, -2.0000' "$smoke/out.txt" \
    || fail "rs274 ran but its output is not as expected: $(cat "$smoke/out.txt")"
rm -rf "$smoke"

echo "rs274 binary:  $bin"
echo "rs274 wrapper: $run   (usage: $run IN.ngc OUT.txt)"
