#!/bin/sh
# Screenshots of the real MeshLab 2020.09 GUI (Debian's `meshlab`) under Xvfb
# with a given build of our plugin, driven by xdotool:
#
#   meshlab_plugin/screenshots.sh PLUGIN.so CLOUD.ply OUTDIR
#
# writes OUTDIR/meshlab_menu.png (Filters > Remeshing, Simplification and
# Reconstruction, with our two entries) and OUTDIR/meshlab_closed_dialog.png
# (the parameter dialog of "Lexicographic closed reconstruction"), then sets
# Seed source to "selection", presses Apply and writes
# OUTDIR/meshlab_closed_result.png (the new layer over the cloud, the log).
# CLOUD.ply should carry a vertex selection (PLY vertex flags: e.g. saved by
# PyMeshLab with save_vertex_flag=True after a conditional selection), or the
# last shot shows the "no selected vertex" error. The clicks are screen positions on a 1280x900 Xvfb screen with Debian's default Qt
# fonts; look at the images before committing them.
# Needs: meshlab xvfb xdotool imagemagick.
set -eu
plugin=${1:?usage: screenshots.sh PLUGIN.so CLOUD.ply OUTDIR}
cloud=$(cd "$(dirname "$2")" && pwd)/$(basename "$2")
out=${3:?usage: screenshots.sh PLUGIN.so CLOUD.ply OUTDIR}
mkdir -p "$out"
out=$(cd "$out" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
bin=$(sh "$(dirname "$0")/private_meshlab.sh" "$work/meshlab" "$plugin")

cat > "$work/drive.sh" <<DRIVE
set -eu
"$bin/meshlab" "$cloud" > "$work/meshlab.log" 2>&1 &
gui=\$!
sleep 12
win=\$(xdotool search --name MeshLab | head -n 1)
xdotool windowactivate --sync "\$win" 2>/dev/null || true
xdotool windowsize "\$win" 1280 900 windowmove "\$win" 0 0
sleep 1
# MeshLab's window may not take the size asked: the black screen around it is trimmed
shot() { import -window root "\$1"; convert "\$1" -bordercolor black -border 1 -trim +repage "\$1"; }
xdotool mousemove 121 10 click 1            # Filters
sleep 1
xdotool mousemove 275 161; sleep 0.5        # Remeshing, Simplification and Reconstruction
xdotool mousemove 276 161; sleep 1.5
shot "$out/meshlab_menu.png"
xdotool mousemove 470 330; sleep 0.3
xdotool mousemove 470 362; sleep 0.5        # Lexicographic closed reconstruction
xdotool click 1; sleep 3
shot "$out/meshlab_closed_dialog.png"
xdotool mousemove 310 298 click 1; sleep 1  # Seed source
xdotool key Down Return; sleep 1            # automatic -> selection
xdotool mousemove 346 577 click 1; sleep 15 # Apply
xdotool mousemove 120 577 click 1; sleep 3  # Close
shot "$out/meshlab_closed_result.png"
kill "\$gui"
DRIVE
xvfb-run -a -s "-screen 0 1280x900x24" sh "$work/drive.sh"
echo "$out/meshlab_menu.png $out/meshlab_closed_dialog.png $out/meshlab_closed_result.png"
