#!/usr/bin/env bash
# Fetches the published MVMoE test sets and reference solutions (RoyalSkye/Routing-MVMoE, MIT)
# and ReLD's CVRP LKH sets and CVRPLib X instances (ziweileonhuang/reld-nco, MIT) into DIR
# (default: data/), in the layout nco-eval's suites expect (data.root=DIR):
#   DIR/mvmoe/<VARIANT>/*.pkl   DIR/reld/*.txt   DIR/cvrplib-x/*.vrp,*.sol   DIR/solomon/*.txt
# Needs git and network access. The RouteFinder test sets live on the Hugging Face hub
# (ai4co/routefinder); fetch them with its own tools into DIR/routefinder/.
set -euo pipefail
dir="${1:-data}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$dir"

git clone --depth 1 --filter=blob:none --sparse https://github.com/RoyalSkye/Routing-MVMoE "$tmp/mvmoe"
git -C "$tmp/mvmoe" sparse-checkout set data
mkdir -p "$dir/mvmoe" "$dir/solomon"
for v in "$tmp"/mvmoe/data/*/; do
  name="$(basename "$v")"
  case "$name" in
    Vrp-Set-Solomon) cp "$v"/*.txt "$dir/solomon/" 2>/dev/null || true ;;
    *) [ -n "$(ls "$v"/*.pkl 2>/dev/null)" ] && mkdir -p "$dir/mvmoe/$name" && cp "$v"/*.pkl "$dir/mvmoe/$name/" ;;
  esac
done

git clone --depth 1 --filter=blob:none --sparse https://github.com/ziweileonhuang/reld-nco "$tmp/reld"
git -C "$tmp/reld" sparse-checkout set CVRP/data
mkdir -p "$dir/reld" "$dir/cvrplib-x"
cp "$tmp"/reld/CVRP/data/vrp*_test_lkh.txt "$dir/reld/" 2>/dev/null || true
cp "$tmp"/reld/CVRP/data/VRPLib/X/* "$dir/cvrplib-x/" 2>/dev/null || cp "$tmp"/reld/CVRP/data/VRPLib/X-* "$dir/cvrplib-x/" 2>/dev/null || true

echo "fetched into $dir:"
du -sh "$dir"/* 2>/dev/null
echo "evaluate with: nco-eval --checkpoint MODEL --suite mvmoe100 data.root=$dir"
