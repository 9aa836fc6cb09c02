#!/usr/bin/env bash
# Builds the Debian package with cpack, unpacks it into a temporary root and runs the
# installed program from there: --version, then a short training and a simulated dispense.
# Fails when the package declares no runtime dependencies, when the installed program still
# names the source tree, or when any step fails.
# Usage: package_runs.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build_dir=$1
source_dir=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

(cd "$build_dir" && cpack -G DEB -B "$work/package" >"$work/cpack.log" 2>&1) || {
  cat "$work/cpack.log"; exit 1; }
deb=$(find "$work/package" -maxdepth 1 -name 'granular_*.deb' | head -n 1)
[[ -n "$deb" ]] || { echo "no granular_*.deb in $work/package"; ls -l "$work/package"; exit 1; }

depends=$(dpkg-deb --field "$deb" Depends)
echo "Depends: $depends"
for lib in libc6 libstdc++6 libsqlite3 libyaml-cpp libopencv-core; do
  grep -q "$lib" <<<"$depends" || { echo "the package does not declare $lib"; exit 1; }
done

dpkg-deb -x "$deb" "$work/root"
granular="$work/root/usr/bin/granular"
for program in granular granular-rig-world granular-rig-mcu granular-rig-robot granular-rig-camera; do
  [[ -x "$work/root/usr/bin/$program" ]] || { echo "missing /usr/bin/$program"; exit 1; }
done
[[ -f "$work/root/usr/share/granular/motion/primitives.yaml" ]] || { echo "missing motion data"; exit 1; }
[[ -f "$work/root/usr/share/granular/materials/silica_sand_70mesh.yaml" ]] || {
  echo "missing material presets"; exit 1; }
for file in controller/rapid/GranularEgm.mod controller/rw6/SIO.cfg controller/rw6/MOC.cfg \
            controller/README.md cells/hardware-example.yaml; do
  [[ -f "$work/root/usr/share/granular/$file" ]] || { echo "missing $file"; exit 1; }
done
if grep -q --binary-files=text "$source_dir/host/motion/data" "$granular"; then
  echo "the installed granular names the source tree's motion data"; exit 1
fi

"$granular" --version
# No environment override may point back at the build tree.
unset GRANULAR_DATA_DIR GRANULAR_MOTION_DATA GRANULAR_MATERIALS_DIR
cd "$work"
"$granular" train --trials 12 --store "$work/store.sqlite" >"$work/train.log" 2>&1 || {
  cat "$work/train.log"; exit 1; }
"$granular" dispense --target 60 --container 2200 --seed 9 --store "$work/store.sqlite" --json \
  >"$work/dispense.json"
cat "$work/dispense.json"
grep -q '"within_tolerance": *true' "$work/dispense.json"
