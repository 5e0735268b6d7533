#!/bin/sh
# Screenshots of the real MeshLab 2020.09 GUI (Debian's `meshlab`) under Xvfb
# with a given build of our plugin, driven by xdotool; the seeding selection
# is made in the GUI with MeshLab's own rectangle selection (Edit > Select
# Vertices, one drag), not loaded from a file:
#
#   meshlab_plugin/screenshots.sh PLUGIN.so TORUS.ply SHEET.ply OUTDIR [closed|open|both]
#
# closed (TORUS.ply: a torus cloud in the xy plane, seen from above at start):
#   OUTDIR/meshlab_menu.png          Filters > Remeshing, Simplification and
#                                    Reconstruction with our two entries, over
#                                    the rectangle-selected part of the tube
#   OUTDIR/meshlab_closed_dialog.png the dialog, Seed source = selectedpart
#   OUTDIR/meshlab_closed_result.png the new layer over the cloud and the log
# open (SHEET.ply: an open scan, a height field over the xy plane):
#   OUTDIR/meshlab_open_dialog.png   the dialog, Boundary source = selectedregion
#   OUTDIR/meshlab_open_result.png   the patch of the rectangle-selected region
# The clicks are screen positions on a 1280x900 Xvfb screen with Debian's
# default Qt fonts; look at the images before committing them.
# Needs: meshlab xvfb xdotool imagemagick.
set -eu
usage="usage: screenshots.sh PLUGIN.so TORUS.ply SHEET.ply OUTDIR [closed|open|both]"
plugin=${1:?$usage}
torus=$(cd "$(dirname "${2:?$usage}")" && pwd)/$(basename "$2")
sheet=$(cd "$(dirname "${3:?$usage}")" && pwd)/$(basename "$3")
out=${4:?$usage}
which=${5:-both}
mkdir -p "$out"
out=$(cd "$out" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
bin=$(sh "$(dirname "$0")/private_meshlab.sh" "$work/meshlab" "$plugin")

cat > "$work/common.sh" <<COMMON
set -eu
start() {  # start the GUI on a cloud, window at 0,0
  "$bin/meshlab" "\$1" > "$work/meshlab.log" 2>&1 &
  gui=\$!
  sleep 12
  win=\$(xdotool search --name MeshLab | head -n 1)
  xdotool windowactivate --sync "\$win" 2>/dev/null || true
  xdotool windowsize "\$win" 1280 900 windowmove "\$win" 0 0
  sleep 1
}
# MeshLab's window may not take the size asked: the black screen around it is trimmed
shot() { import -window root "\$1"; convert "\$1" -bordercolor black -border 1 -trim +repage "\$1"; }
select_rectangle() {  # Edit > Select Vertices, then one drag from (\$1,\$2) to (\$3,\$4)
  xdotool mousemove 75 10 click 1; sleep 1
  xdotool mousemove 133 334 click 1; sleep 1
  xdotool mousemove "\$1" "\$2" mousedown 1; sleep 0.3
  xdotool mousemove \$(( (\$1 + \$3) / 2 )) \$(( (\$2 + \$4) / 2 )); sleep 0.3
  xdotool mousemove "\$3" "\$4"; sleep 0.3
  xdotool mouseup 1; sleep 1
}
open_filter_menu() {  # Filters > Remeshing, Simplification and Reconstruction
  xdotool mousemove 121 10 click 1; sleep 1
  xdotool mousemove 275 161; sleep 0.5
  xdotool mousemove 276 161; sleep 1.5
}
choose() {  # the entry at y = \$1 of the open submenu
  xdotool mousemove 470 330; sleep 0.3
  xdotool mousemove 470 "\$1"; sleep 0.5
  xdotool click 1; sleep 3
}
apply_and_close() {  # Apply, wait for the run, Close, scroll the log up one step
  xdotool mousemove 346 577 click 1; sleep "\$1"
  xdotool mousemove 120 577 click 1; sleep 3
  xdotool mousemove 640 640 click 4; sleep 1
}
COMMON

cat > "$work/closed.sh" <<CLOSED
. "$work/common.sh"
start "$torus"
select_rectangle 310 330 425 420             # across the right side of the tube
open_filter_menu
shot "$out/meshlab_menu.png"
choose 362                                   # Lexicographic closed reconstruction
xdotool mousemove 310 298 click 1; sleep 1   # Seed source
xdotool key Down Down Down Down Return; sleep 1   # automatic -> selectedpart
shot "$out/meshlab_closed_dialog.png"
apply_and_close 15
shot "$out/meshlab_closed_result.png"
kill "\$gui"
CLOSED

cat > "$work/open.sh" <<OPEN
. "$work/common.sh"
start "$sheet"
select_rectangle 120 250 320 470             # the middle of the sheet
open_filter_menu
choose 387                                   # Lexicographic open patch
xdotool mousemove 319 298 click 1; sleep 1   # Boundary source
xdotool key Down Down Down Return; sleep 1   # selection -> selectedregion
shot "$out/meshlab_open_dialog.png"
apply_and_close 15
xdotool mousemove 217 300 click 1; xdotool key Escape; sleep 1   # leave the selection tool
xdotool mousemove 217 480 mousedown 1; sleep 0.2   # tilt the view: the sheet's relief
xdotool mousemove 217 430; sleep 0.2
xdotool mousemove 217 380; sleep 0.2
xdotool mouseup 1; sleep 0.5
xdotool mousemove 640 800; sleep 1           # off the canvas: no trackball drawn
shot "$out/meshlab_open_result.png"
kill "\$gui"
OPEN

case $which in
  closed|both) xvfb-run -a -s "-screen 0 1280x900x24" sh "$work/closed.sh" ;;
esac
case $which in
  open|both) xvfb-run -a -s "-screen 0 1280x900x24" sh "$work/open.sh" ;;
esac
ls "$out"/meshlab_*.png
