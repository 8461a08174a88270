#!/usr/bin/env bash
# Spray records: import a season's applications into a GeoPackage, correct one, ask an inspector's
# questions (by field, date, ingredient, region), predict residues and the earliest safe harvest.
# Run from the repository root with agriplan on PATH (make demo); writes into out/records/.
set -euo pipefail
export COLUMNS=${COLUMNS:-120}
OUT=out/records
EX=examples/records
DB=$OUT/records.gpkg
mkdir -p "$OUT"
rm -f "$DB" "$DB"-wal "$DB"-shm

echo "== import 100 applications on 10 vine blocks (one transaction), checked against the blocks"
agriplan records add $EX/applications.csv --db "$DB" --fields $EX/jojo_blocks.geojson

echo "== a correction: record 92 was sprayed at 0.8 kg/ha, not 1.0 (a new record replaces it)"
agriplan records add $EX/correction.csv --db "$DB" --fields $EX/jojo_blocks.geojson
agriplan records list --db "$DB" --field 2019-a-3 --start 2025-08-01 --all

echo "== a late spot spray with a user's own (fictional) product from $EX/my_products.toml"
agriplan records add $EX/late_spray.csv --db "$DB" --products $EX/my_products.toml \
  --fields $EX/jojo_blocks.geojson

echo "== the inspector: every boscalid application on block 2019-a-3 in 2025, as JSON"
agriplan records list --db "$DB" --field 2019-a-3 --ingredient boscalid --start 2025-01-01 \
  --end 2025-12-31 --json > $OUT/inspection_2019-a-3.json
echo "wrote $OUT/inspection_2019-a-3.json"

echo "== totals of each active ingredient by field and season, and by region (a polygon layer)"
agriplan records totals --db "$DB" --by field,season --start 2025-01-01
agriplan records totals --db "$DB" --by region,season --regions $EX/jojo_regions.geojson

echo "== residues on block 2019-a-3 for a harvest on 2025-09-10: MRL, safe date, PHI"
agriplan records residue --db "$DB" --field 2019-a-3 --start 2025-01-01 --harvest 2025-09-10 \
  --products $EX/my_products.toml
agriplan records residue --db "$DB" --field 2019-a-3 --start 2025-01-01 --at 2025-09-10 \
  --ingredient boscalid --raster $OUT/boscalid_2025-09-10.tif --cell-m 1 \
  --fields $EX/jojo_blocks.geojson > /dev/null
agriplan records residue --db "$DB" --field 2019-a-3 --start 2025-01-01 --at 2025-09-10 \
  --ingredient boscalid --raster $OUT/boscalid_2025-09-10.geojson --cell-m 2 > /dev/null
echo "wrote $OUT/boscalid_2025-09-10.tif and .geojson"

echo "== bad input is refused and the store stays as it was"
printf '%s\n' "$(head -1 $EX/applications.csv)" \
  "$(sed -n 2p $EX/applications.csv | sed 's/,Topas,0.2,/,Topas,20,/')" > $OUT/bad_dose.csv
if agriplan records add $OUT/bad_dose.csv --db "$DB"; then echo "unexpected: accepted"; exit 1; fi

echo "== exports for a GIS: GeoJSON (WGS84), GeoPackage and CSV"
agriplan records export $OUT/records.geojson --db "$DB"
agriplan records export $OUT/records_2019-a-3.csv --db "$DB" --field 2019-a-3
agriplan records export $OUT/records_copy.gpkg --db "$DB" --start 2025-01-01
