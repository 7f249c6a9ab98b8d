#!/usr/bin/env bash
# A 4-shard, 40-run cut campaign through a real one-node Slurm (scripts/slurm_local.sh): one
# array task is killed with SIGKILL while it flies, the campaign shows it failed, the task is
# resubmitted (it resumes), the merge runs, and the merged result equals the single-process
# campaign byte for byte (summary.json apart from its wall time); then a 2-shard sweep through the
# array and its merge job equals the single-process sweep. Exit 77 (ctest: skipped) where
# Slurm cannot start, e.g. without root.
# Usage: slurm_campaign_test.sh AMFCE SOURCE_DIR WORK_DIR
set -euo pipefail
amfce=$1 src=$2 work=$3
fail() { echo "FAIL: $*" >&2; exit 1; }
rm -rf "$work" && mkdir -p "$work" && cd "$work"

rc=0
env_line=$("$src/scripts/slurm_local.sh" start "$work/slurm") || rc=$?
if [ "$rc" -eq 77 ]; then echo "SKIPPED: Slurm cannot start here"; exit 77; fi
[ "$rc" -eq 0 ] || fail "the local Slurm did not start (exit $rc)"
trap '"$src/scripts/slurm_local.sh" stop "$work/slurm"' EXIT
eval "$env_line"
export PATH="$PATH:/usr/sbin"

# Waits (at most $2 s) until job $1 has left the queue.
wait_gone() {
  local t=0
  while [ -n "$(squeue -h -j "$1" -o %i 2>/dev/null)" ]; do
    sleep 0.2; t=$((t + 1)); [ "$t" -lt $(( $2 * 5 )) ] || fail "job $1 still queued after $2 s"
  done
}

"$amfce" montecarlo cut --runs 40 --seed 3 --threads 1 --quiet --out single
sub=$("$amfce" montecarlo cut --runs 40 --seed 3 --threads 1 --slurm --shards 4 --out camp)
echo "$sub"
array=$(echo "$sub" | sed -n 's/^submitted array job \([0-9]*\) .*merge job \([0-9]*\) .*/\1/p')
merge=$(echo "$sub" | sed -n 's/^submitted array job \([0-9]*\) .*merge job \([0-9]*\) .*/\2/p')
[ -n "$array" ] && [ -n "$merge" ] || fail "no job ids in: $sub"
grep -q -- '--array=0-3' camp/campaign.sbatch || fail "campaign.sbatch is not a 4-task array"

# Kill a task that is flying and has recorded at least one run.
victim=""
for _ in $(seq 1 600); do
  for t in 0 1 2 3; do
    if [ -s "camp/.shard_$t.partial/runs.partial" ] && [ -n "$(squeue -h -j "${array}_$t" -t R -o %i 2>/dev/null)" ]; then
      victim=$t; break 2
    fi
  done
  sleep 0.05
done
[ -n "$victim" ] || fail "no array task seen running"
scancel --full --signal=KILL "${array}_$victim"
echo "killed task ${array}_$victim with SIGKILL"
wait_gone "$array" 120
scancel "$merge" 2>/dev/null || true   # its afterok can no longer be met
status_rc=0
status=$("$amfce" campaign status camp) || status_rc=$?
echo "$status"
[ "$status_rc" -eq 1 ] || fail "campaign status exits $status_rc with a failed shard (want 1)"
echo "$status" | grep -q "^shard_$victim  *failed" || fail "campaign status does not show shard_$victim failed"
recorded=$(wc -l < "camp/.shard_$victim.partial/runs.partial")  # whole lines: a torn one has no line break
[ "$recorded" -lt 10 ] || fail "the killed shard had finished all its runs"

# Resubmit the failed task (it resumes), then the merge after it.
new=$(sbatch --parsable --array="$victim" camp/campaign.sbatch | cut -d';' -f1)
merge2=$(sbatch --parsable --dependency="afterany:$array,afterok:$new" camp/merge.sbatch | cut -d';' -f1)
echo "resubmitted task $victim as job $new, merge job $merge2"
wait_gone "$new" 120
wait_gone "$merge2" 60
grep -q "resume: $recorded of 10 runs recorded, flying the $((10 - recorded)) missing" "camp/logs/shard_$victim.log" ||
  fail "the resubmitted task did not resume: $(cat "camp/logs/shard_$victim.log")"
[ -f camp/merged/summary.json ] || fail "no merged result; merge log: $(cat camp/logs/merge.log 2>/dev/null)"
cmp single/runs.csv camp/merged/runs.csv || fail "merged runs.csv differs from the single process's"
cmp single/runs.records camp/merged/runs.records || fail "merged runs.records differs"
diff <(grep -v '"wall_time_s"' single/summary.json) <(grep -v '"wall_time_s"' camp/merged/summary.json) ||
  fail "merged summary.json differs from the single process's"
"$amfce" campaign status camp || fail "campaign status does not show every shard finished"
echo "campaign: killed shard $victim after $recorded recorded runs, resumed, merged == single process"

# A sweep through the array: 2 grid points x 6 runs of a short flight as 2 array tasks (sweep
# shards), merged by the dependent job into the single-process sweep.
printf 'mission:\n  - {type: takeoff, altitude: 1.0, duration: 1.0}\n  - {type: hold, duration: 0.5}\n  - {type: land, duration: 1.0}\n' > short.yaml
grid=(--grid controller.gamma=0.3,0.5 --runs 6 --seed 3 --threads 1)
"$amfce" sweep short.yaml "${grid[@]}" --quiet --out sweep_single
sub=$("$amfce" sweep short.yaml "${grid[@]}" --slurm --shards 2 --out swcamp)
echo "$sub"
sw_array=$(echo "$sub" | sed -n 's/^submitted array job \([0-9]*\) .*merge job \([0-9]*\) .*/\1/p')
sw_merge=$(echo "$sub" | sed -n 's/^submitted array job \([0-9]*\) .*merge job \([0-9]*\) .*/\2/p')
[ -n "$sw_array" ] && [ -n "$sw_merge" ] || fail "no job ids in: $sub"
wait_gone "$sw_array" 120
wait_gone "$sw_merge" 60
[ -f swcamp/merged/sweep.csv ] || fail "no merged sweep; logs: $(cat swcamp/logs/*.log 2>/dev/null)"
for f in sweep.csv sweep.md point_0/runs.csv point_0/runs.records point_1/runs.csv point_1/runs.records; do
  cmp "sweep_single/$f" "swcamp/merged/$f" || fail "merged sweep's $f differs from the single process's"
done
for p in point_0 point_1; do
  diff <(grep -v '"wall_time_s"' "sweep_single/$p/summary.json") <(grep -v '"wall_time_s"' "swcamp/merged/$p/summary.json") ||
    fail "merged sweep's $p/summary.json differs from the single process's"
done
sw_status=$("$amfce" campaign status swcamp) || fail "campaign status of the sweep: not every shard finished: $sw_status"
echo "$sw_status"
echo "$sw_status" | grep -q "^2 shards of a sweep of 2 points: 2 finished, 0 running, 0 failed, 0 pending; merged into" ||
  fail "campaign status of the sweep does not say it is finished and merged"
echo "PASS: killed shard $victim after $recorded recorded runs, resumed, merged == single process; a 2-shard sweep merged == the single-process sweep"
