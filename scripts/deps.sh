#!/bin/sh
# Check the Debian packages gearqual builds and tests with. As root, install the
# missing ones; otherwise print the exact apt-get line and fail.
set -u
PKGS="build-essential pkg-config liblapacke-dev libopenblas-dev libfftw3-dev libsundials-dev libhpdf-dev libcairo2-dev libfontconfig-dev libpng-dev libosmesa6-dev libinih-dev libjansson-dev libnlopt-dev nettle-dev check poppler-utils qpdf fonts-dejavu-core fonts-dejavu-extra"
missing=""
for p in $PKGS; do
    st=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null)
    case "$st" in *"install ok installed"*) ;; *) missing="$missing $p" ;; esac
done
[ -z "$missing" ] && exit 0
if [ "$(id -u)" = 0 ]; then
    echo "gearqual: installing missing packages:$missing" >&2
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq >&2 || { echo "gearqual: apt-get update failed" >&2; exit 1; }
    apt-get install -y -qq --no-install-recommends $missing >&2 || { echo "gearqual: apt-get install failed" >&2; exit 1; }
    exit 0
fi
echo "gearqual: missing packages. Run as root:" >&2
echo "    sudo apt-get install -y$missing" >&2
exit 1
