#!/usr/bin/env bash
# `make demo`: the sample inner-cell seed meter end to end — inspect the drawings, run the soybean
# scene (about 500 seeds, 3 s simulated), write its report. Output goes to demo/.
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p demo
for dxf in samples/*.dxf; do
    name=$(basename "$dxf" .dxf)
    seedsim inspect "$dxf" --png "demo/$name.png"
done
seedsim run samples/inner_cell_soybean.toml -o demo/inner_cell_soybean --overwrite
echo
echo "Report: $(pwd)/demo/inner_cell_soybean/report.html"
