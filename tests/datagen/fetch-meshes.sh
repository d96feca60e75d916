#!/usr/bin/env bash
# Fetch real object meshes for objrec-datagen (--meshes DIR) from Debian's libcgal-demo package, whose
# usr/share/doc/libcgal-dev/data.tar.gz holds CGAL's data/meshes/*.off (arbitrary units; the generator scales
# them to household size).
#
# Usage: tests/datagen/fetch-meshes.sh DEST
#   Idempotent: exits at once when DEST already holds every mesh that the package has. Needs `apt-get download`
#   (works as root without installing anything); set LIBCGAL_DEMO_DEB=/path/to/libcgal-demo_*.deb to use a .deb
#   you already have. Prints the meshes it copied. Exit status: 0 ok, 1 usage, 2 download/extract failed.
set -euo pipefail

if [[ $# -ne 1 || "$1" == -* ]]; then
  echo "usage: $0 DEST" >&2
  exit 1
fi
dest=$1
names=(bull elk head diplodocus armadillo man bunny00 cheese turbine femur mushroom blade pig knot1 bones blobby)
stamp="$dest/.fetched-from-libcgal-demo"

mkdir -p "$dest"
if [[ -f "$stamp" ]]; then
  missing=0
  while read -r f; do [[ -s "$dest/$f" ]] || missing=1; done <"$stamp"
  if [[ $missing -eq 0 ]]; then
    echo "meshes already in $dest ($(wc -l <"$stamp") files)"
    exit 0
  fi
fi

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
deb=${LIBCGAL_DEMO_DEB:-}
if [[ -z "$deb" ]]; then
  if ! (cd "$work" && apt-get download libcgal-demo >"$work/apt.log" 2>&1); then
    echo "error: 'apt-get download libcgal-demo' failed (run 'apt-get update' first?):" >&2
    cat "$work/apt.log" >&2
    exit 2
  fi
  deb=$(ls "$work"/libcgal-demo_*.deb)
fi
dpkg-deb -x "$deb" "$work/x" || { echo "error: cannot unpack $deb" >&2; exit 2; }
data=$(find "$work/x" -name data.tar.gz -path '*libcgal*' | head -n 1)
if [[ -z "$data" ]]; then
  echo "error: no data.tar.gz in $deb (package layout changed? see: dpkg-deb -c $deb)" >&2
  exit 2
fi

# Only the meshes we want, in whichever of .off / .stl the package has.
tar tzf "$data" >"$work/list"
wanted=()
for n in "${names[@]}"; do
  for ext in off stl; do
    member=$(grep -E "(^|/)meshes/$n\.$ext$" "$work/list" | head -n 1 || true)
    [[ -n "$member" ]] && wanted+=("$member")
  done
done
if [[ ${#wanted[@]} -eq 0 ]]; then
  echo "error: none of the meshes found in $data" >&2
  exit 2
fi
tar xzf "$data" -C "$work" "${wanted[@]}"
: >"$stamp.tmp"
for m in "${wanted[@]}"; do
  cp "$work/$m" "$dest/"
  basename "$m" >>"$stamp.tmp"
done
mv "$stamp.tmp" "$stamp"
echo "copied ${#wanted[@]} meshes to $dest: $(tr '\n' ' ' <"$stamp")"
