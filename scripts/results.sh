#!/usr/bin/env bash
# Regenerate the committed results (docs/results.md's inputs under results/) from nothing:
# the training runs (the sweep), a distilled student, the benchmark and the headroom table of
# each variant with ten seeds, the shipped policies' cards and the documents.  Each stage skips
# what exists (delete a file to redo its stage).
# Usage: scripts/results.sh [PYTHON] [VARIANT ...]   (default .venv/bin/python; random note)
#        ALGOS="ppo a2c" scripts/results.sh ...        (the algorithms trained and benchmarked,
#                                                      default ppo; the student is PPO's)
set -euo pipefail
cd "$(dirname "$0")/.."
py=${1:-.venv/bin/python}
shift || true
variants=${*:-random note}
algos=${ALGOS:-ppo}
runs=runs/sweep
mkdir -p results/benchmark results/headroom runs/distill

set_of() { case $1 in random) echo random-v2 ;; *) echo $1-v2 ;; esac; }

variant() {  # VARIANT: its ten seeds, student, headroom and benchmark
    local v=$1 set
    set=$(set_of $v)
    # 1. ten seeds of each algorithm (train.py's defaults), two at a time
    $py -m agents.training.sweep --algos "${algos// /,}" --seeds 0-9 --variants $v --out $runs
    local learned=() a
    for a in $algos; do learned+=("$a:$runs/$v/$a/seed*/best" "$a:$runs/$v/$a/seed*"); done
    # 2. one student distilled from the ten seeds' best checkpoints
    local out=runs/distill/$v/seed0
    if [ ! -e "$out/model.zip" ]; then
        $py -m agents.training.distill prepare --variant $v --teachers "$runs/$v/ppo/seed*/best" \
            --cache runs/distill/cache_$v --workers 2
        $py -m agents.training.distill student --variant $v --teachers "$runs/$v/ppo/seed*/best" \
            --cache runs/distill/cache_$v --init $runs/$v/ppo/seed0/best --out "$out"
    fi
    # 3. the planner on the first 60 test scenarios (the constant chosen on 1000 validation ones)
    #    beside 4. the benchmark: 1000 test scenarios, the constant chosen on 1000 validation ones
    [ -e results/headroom/$v.json ] || $py -m agents.benchmark.headroom --variants $v \
        --episodes 60 --validation-episodes 1000 --plan-episodes 60 --plan-every 4 \
        --json results/headroom/$v.json &
    [ -e results/benchmark/$set.json.gz ] || $py -m agents.benchmark --policies \
        "${learned[@]}" "ppo:$out" oracle \
        --scenarios $set --episodes 1000 --validation-episodes 1000 --workers 1 --no-progress \
        --json results/benchmark/$set.json.gz
    wait
}

for v in $variants; do variant $v; done

[ -z "${NO_DOCS:-}" ] || exit 0  # NO_DOCS=1: the variants' results only

# 5. the shipped policies (agents/pretrained/) and their cards, for the variants not shipped yet
ship=()
for v in $variants; do
    case $v in random) name=ppo ;; *) name=ppo-$v ;; esac
    [ -e agents/pretrained/$name/seed0/card.json ] || ship+=("$v")
done
[ ${#ship[@]} -eq 0 ] || $py scripts/make_pretrained.py --variants "${ship[@]}"

# 6. the training records (configs, results, validation histories; no models) and the documents
$py scripts/results_doc.py --copy-runs $runs --figures
