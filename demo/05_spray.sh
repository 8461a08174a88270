#!/usr/bin/env bash
# The spraying robot (Ogawa et al.): robot against person on flat paper (GLCM ASM / IDM / CON,
# Fig. 9 profiles), canopy following at 50 / 100 / 200 mm/s (Fig. 11), uniformity of real
# photos, and one application record per sprayed unit. Writes into out/spray/.
set -euo pipefail
out=out/spray
mkdir -p "$out"
rm -f "$out/records.gpkg"

echo "-- the paper's experiments (seed 1): robot vs person at 300 mm, 200 mm/s; canopy following"
agriplan spray experiment --out "$out" --seed 1 --units 3 \
    --db "$out/records.gpkg" --product Topas --dose 0.25

echo "-- uniformity of the bundled card images and of a real photograph (one row per image),"
echo "   all at 256 px across (texture figures depend on the pixel size), with profiles and a table"
agriplan spray uniformity examples/spray/robot_card.png examples/spray/person_card.png \
    examples/spray/brick.png "$out/robot_card.png" "$out/person_card.png" --width-px 256 \
    --plot "$out/uniformity.png" --csv "$out/uniformity.csv"

echo "-- the same with several offsets (1 and 2 px; 0 and 90 degrees) as JSON"
agriplan spray uniformity examples/spray/person_card.png --distance 1 --distance 2 \
    --angle 0 --angle 90 --json

echo "-- the follower over a measured canopy profile (CSV), with its figure"
agriplan spray follow --canopy examples/spray/canopy_profile.csv --out "$out/follow_csv.png"

echo "-- a flat-fan nozzle held by a person"
agriplan spray card "$out/person_flat_fan.png" --operator person --nozzle flat-fan --angle 80 --seed 3

echo "-- a speed beyond the manipulator (and the sensor's sampling) is refused"
if agriplan spray follow --speed 2000 2>"$out/error.txt"; then
    echo "expected an error" >&2
    exit 1
fi
cat "$out/error.txt"
ls "$out"
