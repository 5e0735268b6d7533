#!/bin/sh
# A private prefix running Debian's MeshLab 2020.09 with Debian's plugins and
# the given plugin(s), without writing to the system's plugin directory:
#
#   meshlab_plugin/private_meshlab.sh PREFIX build/plugin-2020.09/libfilter_lexfilter.so
#   xvfb-run -a PREFIX/bin/meshlabserver -i cloud.ply -o out.ply -s script.mlx
#   xvfb-run -a PREFIX/bin/meshlab
#
# MeshLab 2020.09 has no variable for its plugin directory: it looks in
# <binary dir>/../lib/x86_64-linux-gnu/meshlab/plugins, so the binaries are
# copied into PREFIX/bin (their RUNPATH then finds the common library linked
# into PREFIX/lib/x86_64-linux-gnu/meshlab). Debian's own build of our plugin,
# if installed, is left out so that it cannot shadow the given one.
set -eu
prefix=${1:?usage: private_meshlab.sh PREFIX PLUGIN.so...}
shift
[ $# -gt 0 ] || { echo "private_meshlab.sh: give at least one plugin .so" >&2; exit 2; }
debian=/usr/lib/x86_64-linux-gnu/meshlab
[ -e "$debian/libmeshlab-common.so" ] || { echo "private_meshlab.sh: Debian's MeshLab is not installed (apt-get install meshlab)" >&2; exit 1; }
lib=$prefix/lib/x86_64-linux-gnu/meshlab
mkdir -p "$prefix/bin" "$lib/plugins"
for exe in meshlab meshlabserver; do
  [ -x "/usr/bin/$exe" ] && cp -f "/usr/bin/$exe" "$prefix/bin/$exe"
done
ln -sf "$debian/libmeshlab-common.so" "$lib/libmeshlab-common.so"
for so in "$debian"/plugins/*.so; do
  case $(basename "$so") in *lexfilter*) continue ;; esac
  ln -sf "$so" "$lib/plugins/"
done
for so in "$@"; do
  [ -f "$so" ] || { echo "private_meshlab.sh: $so not found" >&2; exit 1; }
  ln -sf "$(cd "$(dirname "$so")" && pwd)/$(basename "$so")" "$lib/plugins/"
done
echo "$prefix/bin"
