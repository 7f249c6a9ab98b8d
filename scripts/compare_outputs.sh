#!/usr/bin/env bash
# Byte-for-byte comparison of two builds' outputs: log.csv and metrics.json (wall time removed,
# and the build's commit in the "amfce" provenance object, which differs between any two commits
# by construction; its version and build type stay compared) of hover, circle and cut on both
# engines, and of cut with every other controller (native). For refactors that must not change a
# single result.
# Usage: scripts/compare_outputs.sh REFERENCE_BINARY CANDIDATE_BINARY [WORKDIR]
set -euo pipefail
ref=$1; cand=$2; work=${3:-$(mktemp -d)}
status=0
cases=()
for engine in native mujoco; do for scenario in hover circle cut; do cases+=("$engine $scenario ndo_nftsm"); done; done
for controller in nftsm pid smc; do cases+=("native cut $controller"); done
for c in "${cases[@]}"; do
  read -r engine scenario controller <<<"$c"
  {
    for side in ref cand; do
      bin=$ref; [ "$side" = cand ] && bin=$cand
      out=$work/$side/$engine/$scenario/$controller
      rm -rf "$out"; mkdir -p "$(dirname "$out")"
      "$bin" run "$scenario" --engine "$engine" --controller "$controller" --out "$out" >/dev/null || true
      grep -v '"wall_time_s"' "$out/metrics.json" | sed -E 's/"commit": "[^"]*"/"commit": "-"/' > "$out/metrics.nowall.json"
    done
    for f in log.csv metrics.nowall.json; do
      if cmp -s "$work/ref/$engine/$scenario/$controller/$f" "$work/cand/$engine/$scenario/$controller/$f"; then
        echo "same     $engine $scenario $controller $f"
      else
        echo "DIFFERS  $engine $scenario $controller $f"; status=1
      fi
    done
  }
done
exit $status
