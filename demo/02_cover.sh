#!/usr/bin/env bash
# Coverage planning on single-cell fields: bundled Danish parcels (examples/fields), two machines.
# Writes GeoJSON plans, CSV waypoints and PNG figures into out/cover/.
set -euo pipefail
OUT=out/cover
mkdir -p "$OUT"
FIELDS=examples/fields/dk_parcels.geojson

echo "-- parcel 11 (5.7 ha), 3 m implement, 5 m turning radius, harvest (headlands first)"
agriplan cover "$FIELDS" --id 11 --width 3 --turn-radius 5 --work harvest \
    -o "$OUT/dk11_w3.geojson" --csv "$OUT/dk11_w3.csv" --plot "$OUT/dk11_w3.png"

echo "-- the same parcel, 12 m sprayer boom, 6 m radius, fewest manoeuvres, metrics as JSON"
agriplan cover "$FIELDS" --id 11 --width 12 --turn-radius 6 --work spray --objective manoeuvres \
    --plot "$OUT/dk11_w12.png" --json

echo "-- parcel 20 (3.8 ha), ploughing (headlands last), tracks parallel to boundary edge 0"
agriplan cover "$FIELDS" --id 20 --width 3 --turn-radius 5 --work plough --edge 0 \
    -o "$OUT/dk20_plough.geojson" --plot "$OUT/dk20_plough.png"

echo "-- the sprayer again, its track ends reaching half way over the headland (section control at 50 %)"
agriplan cover "$FIELDS" --id 11 --width 12 --turn-radius 6 --work spray --objective manoeuvres \
    --end-overlap 0.5 --json

echo "-- parcel 11 again with a tractor that may reverse: headland corners worked square"
agriplan cover "$FIELDS" --id 11 --width 3 --turn-radius 5 --reverse \
    --plot "$OUT/dk11_w3_reverse.png" --json

echo "-- the seed's convex field, planned as the seed plans it: its claims beside our plans"
agriplan cover-paper --out "$OUT/paper"

echo "-- a field narrower than the implement: a clear error, exit code 1"
if agriplan cover "$FIELDS" --id 3 --width 80 --turn-radius 5; then
    echo "expected an error" >&2
    exit 1
fi
ls -1 "$OUT"
