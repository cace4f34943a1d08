#!/usr/bin/env bash
# Every committed results directory (a sweep file's `dir: results/...` with a table.md in the
# repository) is a report that its committed files alone reproduce: its points' files are taken
# from the last commit (git archive, so nothing uncommitted or ignored takes part), `nco-sweep
# --report` runs on them in an empty folder, and every report file it writes must equal the
# committed one byte for byte. Then scripts/recompute_results.py recomputes each finished row's
# cells and Avg all from the per-instance files alone (within 0.01 percentage points).
#
#   tests/results/check_committed.sh BIN_DIR SOURCE_DIR
#
# Exit 0: all reproduce; 1: a difference (shown); 77 (skipped): nothing committed to check, or
# the source is not a git checkout.
set -euo pipefail
bin=$(cd "$1" && pwd)
src=$(cd "$2" && pwd)
cd "$src"
git rev-parse --verify -q HEAD > /dev/null || { echo "SKIPPED: $src is not a git checkout"; exit 77; }

checked=0 failed=0
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
while IFS= read -r sweep; do
  dir=$(sed -n 's/^dir: *//p' "$sweep")
  case $dir in results/*) ;; *) continue ;; esac
  git cat-file -e "HEAD:$dir/table.md" 2> /dev/null || continue
  work=$tmp/$checked
  mkdir -p "$work"
  git archive HEAD "$dir" | tar -x -C "$work"
  mkdir -p "$work/expected"
  reports=()
  for f in "$work/$dir"/*.csv "$work/$dir"/*.md; do
    [ -f "$f" ] || continue
    name=$(basename "$f")
    case $name in README.md|provenance.md) continue ;; esac
    mv "$f" "$work/expected/$name"
    reports+=("$name")
  done
  status=0
  (cd "$work" && "$bin/nco-sweep" --config "$src/$sweep" --report > report.log 2>&1) || status=$?
  if [ "$status" -gt 1 ]; then
    echo "FAIL $dir: nco-sweep --report exited with $status"; cat "$work/report.log"; failed=$((failed + 1))
  else
    for name in "${reports[@]}"; do
      if [ ! -f "$work/$dir/$name" ]; then
        echo "FAIL $dir/$name: committed, but the report no longer writes it"; failed=$((failed + 1))
      elif ! cmp -s "$work/expected/$name" "$work/$dir/$name"; then
        echo "FAIL $dir/$name: the committed file differs from what its committed points give:"
        diff "$work/expected/$name" "$work/$dir/$name" | head -20 || true
        failed=$((failed + 1))
      fi
    done
    for must in table.md table.csv; do
      [ -f "$work/expected/$must" ] || { echo "FAIL $dir: $must is not committed"; failed=$((failed + 1)); }
    done
    echo "ok   $dir: ${reports[*]} regenerate byte for byte"
  fi
  # The independent recomputation reads the committed tables, not the regenerated ones.
  for name in table.csv results.csv; do cp "$work/expected/$name" "$work/$dir/$name" 2> /dev/null || true; done
  if command -v python3 > /dev/null; then
    python3 "$src/scripts/recompute_results.py" "$src/$sweep" "$work/$dir" || failed=$((failed + 1))
  else
    echo "note: python3 missing, per-instance recomputation of $dir not run"
  fi
  checked=$((checked + 1))
done < <(find configs/sweeps -name '*.yaml' | sort)

# The learning curve (results/curve*.csv) is computed from the results.csv of the directories its
# sources file lists; those committed files alone must give the committed curve byte for byte.
if git cat-file -e HEAD:results/curve.sources 2> /dev/null; then
  if command -v python3 > /dev/null; then
    work=$tmp/curve
    mkdir -p "$work"
    git archive HEAD results/curve.sources $(git show HEAD:results/curve.sources | sed 's/#.*//; s/:[0-9]*$//; /^ *$/d; s|$|/results.csv|') \
      results/curve.csv results/curve_variants.csv | tar -x -C "$work"
    if (cd "$work" && python3 "$src/scripts/plot_curve.py" --sources results/curve.sources --out regenerated > curve.log 2>&1); then
      for name in curve.csv curve_variants.csv; do
        if cmp -s "$work/results/$name" "$work/regenerated${name#curve}"; then
          echo "ok   results/$name: regenerates byte for byte"
        else
          echo "FAIL results/$name: differs from what results/curve.sources' results.csv files give:"
          diff "$work/results/$name" "$work/regenerated${name#curve}" | head -20 || true
          failed=$((failed + 1))
        fi
      done
    else
      echo "FAIL results/curve.csv: plot_curve.py failed"; cat "$work/curve.log"; failed=$((failed + 1))
    fi
  else
    echo "note: python3 missing, results/curve.csv not regenerated"
  fi
fi

if [ "$checked" = 0 ]; then echo "SKIPPED: no committed results directory"; exit 77; fi
echo "$checked results directories checked, $failed failures"
[ "$failed" = 0 ]
