#!/usr/bin/env bash
# The CPU-scale reproduction campaign (results/README.md): the sweeps of configs/sweeps/cpu/ in a
# fixed order, every point trained and evaluated by binaries built once from one named commit, so
# that every committed number has one provenance.
#
#   scripts/campaign.sh run COMMIT     build COMMIT's apps once into $NCO_CAMPAIGN/COMMIT/src/build,
#                                      take over the points this checkout has committed under
#                                      results/ (finished ones, and half-trained ones parked under
#                                      results/partial/COMMIT/), then run the sweeps that are not
#                                      finished, in order (restartable: run it again after a stop,
#                                      on this machine or a new one; a half-trained point resumes
#                                      exactly from its last checkpoint)
#   scripts/campaign.sh sync COMMIT    copy the finished points' committable files (no checkpoints,
#                                      models only under 2 MiB) into this checkout's results/, write
#                                      each sweep's provenance.md and regenerate its report here;
#                                      park the points still training (their last checkpoint)
#   scripts/campaign.sh status COMMIT  the points of every sweep, done or not
# NCO_SWEEPS (default: the reproduction's seven) the sweeps, in order;
# NCO_CAMPAIGN (default: ../campaign beside this checkout) holds the campaign's own clone, build
# and run directories; NCO_DATA (default: ../shared/data) the published datasets; NCO_NICE (default
# 10) the campaign's niceness, so that work in the foreground keeps the cores it asks for.
set -euo pipefail
# bash reads a script as it runs it, so an edit or a checkout while a campaign runs would change
# the commands it has not read yet: it runs from a private copy instead.
if [ -z "${NCO_CAMPAIGN_REPO:-}" ]; then
  NCO_CAMPAIGN_REPO=$(cd "$(dirname "$0")/.." && pwd)
  export NCO_CAMPAIGN_REPO
  copy=$(mktemp "${TMPDIR:-/tmp}/nco-campaign.XXXXXX")
  cp "$0" "$copy"
  exec bash "$copy" "$@"
fi
[ "$0" = "$NCO_CAMPAIGN_REPO/scripts/campaign.sh" ] || trap 'rm -f "$0"' EXIT
cd "$NCO_CAMPAIGN_REPO"
repo=$(pwd)

# The campaign's order: the issue's tables a-g, the longest points (16x) last. NCO_SWEEPS (names
# under configs/sweeps/cpu/, space-separated) runs another list, e.g. the test-time search sweep,
# whose eval-only points read models the training sweeps committed.
read -r -a sweeps <<< "${NCO_SWEEPS:-mtpomo mvmoe reld stl_carm routefinder_cada curve_4x curve_16x}"
# Files of a finished point that are committed; models are committed below this size.
committed=(point.resolved.yaml point.yaml gaps.csv instances.csv.gz config.resolved.yaml metrics.csv validation.csv
           log.txt point.log weights.sha256)
model_limit=$((2 * 1024 * 1024))
# A half-trained point's checkpoint (weights and optimiser state) is parked below this size.
checkpoint_limit=$((8 * 1024 * 1024))

usage() { sed -n '6,17p' "$0" >&2; exit 2; }
[ $# -eq 2 ] || usage
action=$1
commit=$(git rev-parse --verify "$2^{commit}" 2>/dev/null) || { echo "campaign: '$2' is not a commit of $repo" >&2; exit 2; }
short=${commit:0:12}
root=${NCO_CAMPAIGN:-$repo/../campaign}
mkdir -p "$root"
root=$(cd "$root" && pwd)
data=${NCO_DATA:-$repo/../shared/data}
home=$root/$short
src=$home/src
partial=$repo/results/partial/$short

sweep_dir() {  # the results directory a sweep file names
  sed -n 's/^dir: *//p' "$1/configs/sweeps/cpu/$2.yaml"
}

build() {
  if [ ! -d "$src/.git" ]; then
    echo "campaign: cloning $short into $src"
    git clone -q --no-checkout "$repo" "$src"
    git -C "$src" checkout -q --detach "$commit"
  fi
  if [ ! -x "$src/build/nco-sweep" ]; then
    echo "campaign: building $short's apps in $src/build"
    export CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime CCACHE_BASEDIR=$root/..
    cmake -S "$src" -B "$src/build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DNCO_BUILD_TESTS=OFF > /dev/null
    cmake --build "$src/build" -j "$(nproc)" --target nco-sweep nco-train nco-eval nco-analyze
  fi
  if [ ! -f "$home/provenance.txt" ]; then
    { echo "commit: $commit"; echo "built: $(date -u +%FT%TZ)"; lscpu | sed -n 's/^Model name: *//p' | sed 's/^/cpu: /'
      echo "cores: $(nproc)"; } > "$home/provenance.txt"
  fi
}

# Points this checkout has committed that the campaign's clone lacks: taken over as they are,
# so a new machine continues from the repository instead of starting again.
adopt() {
  local s dir p
  for s in "${sweeps[@]}"; do
    dir=$(sweep_dir "$src" "$s")
    [ -d "$repo/$dir" ] || continue
    # Only points of this campaign's commit: a results directory is one provenance.
    grep -q "$commit" "$repo/$dir/provenance.md" 2>/dev/null || continue
    for p in "$repo/$dir"/*/; do
      [ -f "$p/point.yaml" ] || continue
      local name; name=$(basename "$p")
      [ -f "$src/$dir/$name/point.yaml" ] && continue
      mkdir -p "$src/$dir/$name"
      cp -a "$p/." "$src/$dir/$name/"
      echo "campaign: adopted $dir/$name from $repo"
    done
  done
  # Points a stopped campaign left half-trained, parked by sync: they resume from their checkpoint.
  [ -d "$partial" ] || return 0
  local rel
  while IFS= read -r rel; do
    { [ -f "$src/results/$rel/point.yaml" ] || [ -f "$src/results/$rel/checkpoints/last.pt" ]; } && continue
    mkdir -p "$src/results/$rel"
    cp -a "$partial/$rel/." "$src/results/$rel/"
    echo "campaign: adopted half-trained results/$rel from $partial"
  done < <(cd "$partial" && find . -name point.resolved.yaml -printf '%h\n' | sed 's|^\./||' | sort)
}

# A point still training: what resuming it needs (its fingerprint, configuration, logs so far and
# last checkpoint), parked as results/partial/COMMIT/<sweep dir>/<point>/ so that a new machine
# continues it.
park() {
  local p=$1 rel=$2 f
  [ -f "$p/checkpoints/last.pt" ] || return 0
  [ "$(stat -c %s "$p/checkpoints/last.pt")" -lt "$checkpoint_limit" ] || return 0
  rm -rf "$partial/$rel"
  mkdir -p "$partial/$rel/checkpoints"
  for f in point.resolved.yaml config.resolved.yaml metrics.csv validation.csv log.txt; do
    [ -f "$p/$f" ] && cp -p "$p/$f" "$partial/$rel/$f"
  done
  cp -p "$p/checkpoints/last.pt" "$partial/$rel/checkpoints/last.pt"
  echo "campaign: parked half-trained $rel"
}

run() {
  build
  adopt
  local s status
  for s in "${sweeps[@]}"; do
    echo "campaign: $(date -u +%FT%TZ) sweep $s starts" | tee -a "$home/campaign.log"
    status=0
    (cd "$src" && nice -n "${NCO_NICE:-10}" build/nco-sweep --config "configs/sweeps/cpu/$s.yaml" --jobs 2 "data.root=$data") || status=$?
    echo "campaign: $(date -u +%FT%TZ) sweep $s ends with exit code $status" | tee -a "$home/campaign.log"
    case $status in
      0|1) ;;               # 1: some point failed; its record says why, the others ran
      *) exit "$status" ;;  # interrupted, or a sweep-file or data error: stop here
    esac
  done
}

# provenance.md of one results directory, from the points' records and the campaign's notes.
provenance() {
  local s=$1 dir=$2 out=$repo/$2/provenance.md
  # Every build of the commit that produced points (a new machine builds it again): the committed
  # file's earlier dates, and this one's.
  local builds
  builds=$({ [ -f "$out" ] && sed -n 's/^    built: //p' "$out" | tr ',' '\n'; sed -n 's/^built: //p' "$home/provenance.txt"; } |
    sed 's/^ *//; s/ *$//' | grep -v '^$' | sort -u | paste -sd, - | sed 's/,/, /g')
  {
    echo "# Provenance of \`$dir\`"
    echo
    echo "Every point below was trained and evaluated by the binaries of commit \`$commit\`, built into a"
    echo "folder of their own on each machine that ran points (\`scripts/campaign.sh run $short\`; the build dates"
    echo "below), with"
    echo
    echo "    nice -n ${NCO_NICE:-10} build/nco-sweep --config configs/sweeps/cpu/$s.yaml --jobs 2 data.root=<the published data>"
    echo
    sed "s/^built: .*/built: $builds/; s/^/    /" "$home/provenance.txt"
    echo
    echo "Seconds per point: training, the trainer's clock at its last logged step, over every sitting of a"
    echo "point that was stopped and resumed (its \`metrics.csv\`'s last \`elapsed_s\`; the validation after"
    echo "the last epoch is not in it); evaluation, its \`point.yaml\`'s. One thread each, two points at a"
    echo "time; other work shared the machine at times, so these are upper bounds of what idle cores take:"
    echo
    echo "| point | status | train s | eval s | parameters |"
    echo "|---|---|---:|---:|---:|"
    local p total_train=0 total_eval=0
    for p in "$repo/$dir"/*/; do
      [ -f "$p/point.yaml" ] || continue
      local st tr ev pa
      st=$(sed -n 's/^status: *//p' "$p/point.yaml"); tr=$(sed -n 's/^train_seconds: *//p' "$p/point.yaml")
      # Records before 2026-12-24 kept only the last sitting's seconds; the metrics have them all.
      local logged=""
      [ -f "$p/metrics.csv" ] && logged=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) if ($i == "elapsed_s") c = i } NR > 1 && c { v = $c } END { print v }' "$p/metrics.csv")
      [ -n "$logged" ] && tr=$logged
      ev=$(sed -n 's/^eval_seconds: *//p' "$p/point.yaml"); pa=$(sed -n 's/^parameters: *//p' "$p/point.yaml")
      printf '| %s | %s | %.0f | %.0f | %s |\n' "$(basename "$p")" "$st" "${tr:-0}" "${ev:-0}" "$pa"
      total_train=$(awk -v a="$total_train" -v b="${tr:-0}" 'BEGIN { print a + b }')
      total_eval=$(awk -v a="$total_eval" -v b="${ev:-0}" 'BEGIN { print a + b }')
    done
    printf '| total | | %.0f | %.0f | |\n' "$total_train" "$total_eval"
  } > "$out.tmp"
  mv "$out.tmp" "$out"
}

sync() {
  [ -d "$src" ] || { echo "campaign: no campaign of $short in $root" >&2; exit 2; }
  [ -x "$repo/build/nco-sweep" ] || { echo "campaign: build this checkout first (scripts/setup.sh)" >&2; exit 2; }
  local s dir p name f
  for s in "${sweeps[@]}"; do
    dir=$(sweep_dir "$src" "$s")
    [ -d "$src/$dir" ] || continue
    local any=0
    for p in "$src/$dir"/*/; do
      name=$(basename "$p")
      if ! grep -qx 'status: done' "$p/point.yaml" 2>/dev/null; then park "$p" "${dir#results/}/$name"; continue; fi
      rm -rf "${partial:?}/${dir#results/}/$name"
      mkdir -p "$repo/$dir/$name"
      for f in "${committed[@]}"; do
        [ -f "$p/$f" ] && cp -p "$p/$f" "$repo/$dir/$name/$f"
      done
      # A point run in-process logs the same lines to both; keep one copy.
      if cmp -s "$p/point.log" "$p/log.txt"; then rm -f "$repo/$dir/$name/point.log"; fi
      if [ -f "$p/model.pt" ] && [ "$(stat -c %s "$p/model.pt")" -lt "$model_limit" ]; then cp -p "$p/model.pt" "$repo/$dir/$name/"; fi
      if [ -d "$p/analysis" ]; then rm -rf "$repo/$dir/$name/analysis"; cp -a "$p/analysis" "$repo/$dir/$name/analysis"; fi
      any=1
    done
    [ -d "$partial" ] && find "$partial" -depth -type d -empty -delete
    [ "$any" = 1 ] || continue
    provenance "$s" "$dir"
    "$repo/build/nco-sweep" --config "$repo/configs/sweeps/cpu/$s.yaml" --report > /dev/null || true
    echo "campaign: synced $dir"
  done
}

status() {
  local s
  for s in "${sweeps[@]}"; do
    (cd "$src" && build/nco-sweep --config "configs/sweeps/cpu/$s.yaml" --dry-run "data.root=$data" | sed -n '1p;$p')
  done
}

case $action in
  run) run ;;
  sync) sync ;;
  status) status ;;
  *) usage ;;
esac
