#!/bin/sh
# Reproduces docs/robust/: the quick study tuned on the nominal plant and on the 8 variants
# of robust.toml (100 iterations each, the same budget), then each run's best controller
# on the nominal plant and on the same 100 held-out variants (seed 1001).
#   sh docs/robust/compare.sh [OUT]     (default OUT: docs/robust; from the repository root)
set -e
cosim=${COSIM:-target/release/cosim}
out=${1:-docs/robust}
export IOX2_LOG_LEVEL=${IOX2_LOG_LEVEL:-Error}
$cosim run --quiet --iterations 100 --out "$out/runs/nominal" --force
$cosim run --quiet --iterations 100 --config docs/robust/robust.toml --out "$out/runs/robust" --force
for run in nominal robust; do
  mkdir -p "$out/$run"
  python3 -c "import json,sys; r=json.load(open(sys.argv[1])); json.dump({k: r['best'][k] for k in ('params','objectives','violation')}, open(sys.argv[2],'w'), indent=1)" \
    "$out/runs/$run/result.json" "$out/$run/best.json"
  cp "$out/runs/$run/fig09_front.png" "$out/runs/$run/front.csv" "$out/$run/"
  # best.json holds only the parameters: evaluated under the quick preset, the nominal plant.
  $cosim eval --params-file "$out/$run/best.json" > "$out/$run/eval-nominal.json"
  $cosim eval --params-file "$out/$run/best.json" --variants-of docs/robust/robust.toml \
    --variants-seed 1001 --variants 100 --plot "$out/$run/held_out_deviation.png" > "$out/$run/eval-held-out.json"
done
cp "$out/runs/robust/robust_deviation.png" "$out/robust/"
