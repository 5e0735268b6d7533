#!/bin/sh
# Fetch the MeshLab headers (src/common and vcglib) a plugin is compiled
# against, from Debian's own source packages, into a cache directory.
#
#   meshlab_plugin/fetch_headers.sh 2020.09 [CACHE]   # bookworm's 2020.09+dfsg1-2
#   meshlab_plugin/fetch_headers.sh 2025.07 [CACHE]   # sid's 2025.07~dfsg-4
#
# CACHE defaults to build/meshlab-headers; the result is CACHE/<host>/ with
# src/common and vcglib (plus the orig tarball, kept for a re-run). Only the
# orig tarball is downloaded (`apt-get source --download-only`), nothing is
# built or installed, and the system's apt configuration is not touched: a
# throw-away deb-src list is derived from /etc/apt/sources.list.d/debian.sources
# (same mirrors, `Types: deb-src`, the suite the version lives in).
set -eu

host=${1:?usage: fetch_headers.sh 2020.09|2025.07 [cache dir]}
cache=${2:-$(cd "$(dirname "$0")/.." && pwd)/build/meshlab-headers}
case $host in
  2020.09) suite=bookworm version=2020.09+dfsg1-2 ;;
  2025.07) suite=sid version=2025.07~dfsg-4 ;;
  *) echo "fetch_headers.sh: unknown host '$host' (2020.09 or 2025.07)" >&2; exit 2 ;;
esac
dest=$cache/$host
if [ -f "$dest/.complete" ]; then
  echo "$dest"
  exit 0
fi
system_list=/etc/apt/sources.list.d/debian.sources
[ -r "$system_list" ] || { echo "fetch_headers.sh: $system_list not found (needs a Debian apt configuration)" >&2; exit 1; }

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/parts" "$work/lists/partial" "$dest"
# the first stanza of the system's list (the main archive, not -security),
# turned into a source list for one suite
awk -v suite="$suite" '
  /^[[:space:]]*$/ { if (seen) exit; next }
  /^Types:/ { print "Types: deb-src"; seen = 1; next }
  /^Suites:/ { print "Suites: " suite; next }
  /^#/ { next }
  { print }' "$system_list" > "$work/src.sources"
apt_opts="-o Dir::Etc::SourceList=$work/src.sources -o Dir::Etc::SourceParts=$work/parts -o Dir::State::Lists=$work/lists -o APT::Sandbox::User=root"
# shellcheck disable=SC2086
apt-get $apt_opts -q update >&2
cd "$dest"
# shellcheck disable=SC2086
apt-get $apt_opts -q source --download-only "meshlab=$version" >&2 || {
  # an older revision's .debian.tar.xz may be gone from the pool; the orig
  # tarball is all we need
  ls ./*.orig.tar.* >/dev/null 2>&1 || exit 1
}
orig=$(ls ./*.orig.tar.* | head -n 1)
top=$(tar -tf "$orig" | head -n 1 | cut -d/ -f1)
# vcglib is at the top in 2020.09 and under src/ in 2025.07
tar -xf "$orig" --wildcards "$top/src/common" "$top/vcglib" "$top/src/vcglib" 2>/dev/null || true
[ -d "$top/src/common" ] || { echo "fetch_headers.sh: $orig has no src/common" >&2; exit 1; }
[ -d "$top/vcglib" ] || [ -d "$top/src/vcglib" ] || { echo "fetch_headers.sh: $orig has no vcglib" >&2; exit 1; }
rm -rf common vcglib
mv "$top/src/common" common
if [ -d "$top/vcglib" ]; then mv "$top/vcglib" vcglib; else mv "$top/src/vcglib" vcglib; fi
rm -rf "$top"
echo "$version" > .complete
echo "$dest"
