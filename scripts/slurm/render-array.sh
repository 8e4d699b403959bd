#!/usr/bin/env bash
# Render a veach scene on a Slurm cluster: an array job of N parts, then a merge job.
#
#   scripts/slurm/render-array.sh -n N -o OUT.exr [--png OUT.png] [--dir WORKDIR]
#       [--veach PATH] [--sbatch-arg ARG]... [--wait] -- SCENE [veach render options...]
#
# Submits
#   1. `sbatch --array=0-(N-1)`: task K runs
#        veach render SCENE [options] --part K/N -o WORKDIR/part-K.exr
#      (for every pixel the samples K·spp/N .. (K+1)·spp/N, with the same random streams as
#      the single-machine render);
#   2. `sbatch --dependency=afterok:<array job>`: once every task has succeeded,
#        veach merge WORKDIR/part-0.exr … WORKDIR/part-(N-1).exr -o OUT.exr [--png OUT.png]
#      which checks that the parts belong together and writes bitwise the image that
#      `veach render SCENE [options] -o OUT.exr` writes on one machine.
#
# Options
#   -n N             number of parts (array tasks), ≥ 1
#   -o OUT.exr       the merged image
#   --png OUT.png    also a PNG of the merged image
#   --dir WORKDIR    where the parts and the job logs go (default: OUT.exr's name + .parts/);
#                    must be on a file system that every node sees
#   --veach PATH     the veach binary the nodes run (default: `veach` on PATH, resolved here)
#   --sbatch-arg A   passed to both sbatch calls (repeatable), e.g. --sbatch-arg=--partition=cpu
#                    --sbatch-arg=--time=01:00:00 --sbatch-arg=--cpus-per-task=32
#   --wait           wait for the merge job to end; exit with its status
# sbatch also reads its usual SBATCH_* environment variables (SBATCH_PARTITION, …), and all
# Slurm commands honour SLURM_CONF.
#
# Prints "array job <id>", "merge job <id>". If a task fails, the merge job never runs (afterok):
# rerun only that part, e.g. `sbatch --array=K WORKDIR/part.sh`, then `sbatch WORKDIR/merge.sh`.
# A part that is killed leaves no file behind (parts are written to a temporary name and
# renamed), so a half-written part is never merged.
set -euo pipefail

usage() { sed -n '2,36p' "$0" | sed 's/^# \{0,1\}//'; exit "${1:-2}"; }

n="" out="" png="" dir="" veach="" wait=0
sbatch_args=()
while [[ $# -gt 0 ]]; do
    case "$1" in
        -n) n="$2"; shift 2 ;;
        -o) out="$2"; shift 2 ;;
        --png) png="$2"; shift 2 ;;
        --dir) dir="$2"; shift 2 ;;
        --veach) veach="$2"; shift 2 ;;
        --sbatch-arg) sbatch_args+=("$2"); shift 2 ;;
        --sbatch-arg=*) sbatch_args+=("${1#--sbatch-arg=}"); shift ;;
        --wait) wait=1; shift ;;
        -h|--help) usage 0 ;;
        --) shift; break ;;
        *) echo "render-array.sh: unknown option '$1' (the scene and render options go after --)" >&2; usage ;;
    esac
done
[[ $# -ge 1 ]] || { echo "render-array.sh: no scene given (after --)" >&2; usage; }
[[ "$n" =~ ^[1-9][0-9]*$ ]] || { echo "render-array.sh: -n must be a positive integer, got '$n'" >&2; exit 2; }
[[ -n "$out" ]] || { echo "render-array.sh: -o OUT.exr is required" >&2; exit 2; }
command -v sbatch >/dev/null || { echo "render-array.sh: sbatch not found: is this a Slurm login node?" >&2; exit 1; }

scene="$1"; shift
[[ -e "$scene" ]] || { echo "render-array.sh: $scene: no such file" >&2; exit 1; }
abs() { case "$1" in /*) printf '%s' "$1" ;; *) printf '%s/%s' "$PWD" "$1" ;; esac; }
scene="$(abs "$scene")"
out="$(abs "$out")"
[[ -z "$png" ]] || png="$(abs "$png")"
dir="$(abs "${dir:-$out.parts}")"
if [[ -z "$veach" ]]; then
    veach="$(command -v veach)" || { echo "render-array.sh: veach not on PATH: pass --veach PATH" >&2; exit 1; }
fi
veach="$(abs "$veach")"
[[ -x "$veach" ]] || { echo "render-array.sh: $veach is not executable" >&2; exit 1; }
for a in "$@"; do
    case "$a" in
        --part|--part=*|--time|--time=*|-o|--output|--output=*|--png|--png=*)
            echo "render-array.sh: '$a' is set by the script (use -o/--png before --; --time cannot split a render)" >&2
            exit 2 ;;
    esac
done
mkdir -p "$dir"
rm -f "$dir"/part-*.exr

# The task and merge scripts, with every path quoted once here (printf %q), so that sbatch
# runs them without any further word splitting.
{
    echo '#!/usr/bin/env bash'
    echo 'set -euo pipefail'
    printf 'exec %q render %q' "$veach" "$scene"
    printf ' %q' "$@"
    printf ' --part "${SLURM_ARRAY_TASK_ID}/%d" -o %q/part-"${SLURM_ARRAY_TASK_ID}".exr -q\n' "$n" "$dir"
} > "$dir/part.sh"
{
    echo '#!/usr/bin/env bash'
    echo 'set -euo pipefail'
    printf 'exec %q merge' "$veach"
    for ((k = 0; k < n; k++)); do printf ' %q' "$dir/part-$k.exr"; done
    printf ' -o %q' "$out"
    [[ -z "$png" ]] || printf ' --png %q' "$png"
    echo
} > "$dir/merge.sh"
chmod +x "$dir/part.sh" "$dir/merge.sh"

array_id=$(sbatch --parsable "${sbatch_args[@]}" --job-name=veach-part --chdir="$dir" \
    --array="0-$((n - 1))" --output="$dir/part-%a.log" "$dir/part.sh")
array_id="${array_id%%;*}"
echo "array job $array_id"
merge_flags=()
[[ $wait -eq 0 ]] || merge_flags+=(--wait)
set +e
merge_id=$(sbatch --parsable "${sbatch_args[@]}" "${merge_flags[@]}" --job-name=veach-merge \
    --chdir="$dir" --dependency="afterok:$array_id" --kill-on-invalid-dep=yes \
    --output="$dir/merge.log" "$dir/merge.sh")
status=$?
set -e
echo "merge job ${merge_id%%;*}"
if [[ $wait -eq 1 && $status -ne 0 ]]; then
    echo "render-array.sh: the merge job failed or never ran (status $status); see $dir/*.log" >&2
fi
exit "$status"
