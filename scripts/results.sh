#!/usr/bin/env bash
# Regenerate the committed results (docs/results.md's inputs under results/) from nothing:
# the training runs (the sweep), the distilled students, the benchmark of every variant, the
# headroom tables, the pretrained policies' cards and the documents.  Each stage skips what
# exists (delete a file to redo its stage); two jobs at a time on the cores.
# Usage: scripts/results.sh [PYTHON]     (default .venv/bin/python)
set -euo pipefail
cd "$(dirname "$0")/.."
py=${1:-.venv/bin/python}
runs=runs/sweep
mkdir -p results/benchmark results/headroom runs/distill

# 1. training: ten PPO seeds per variant with a headline table (train.py's defaults)
$py -m agents.training.sweep --algos ppo --seeds 0-9 --variants random,note --out $runs
$py -m agents.training.sweep --algos ppo --seeds 0 --variants strong,gusty --out $runs

# 2. one student distilled from the ten seeds, per variant with ten seeds
for v in random note; do
    out=runs/distill/$v/seed0
    if [ ! -e "$out/model.zip" ]; then
        $py -m agents.training.distill prepare --variant $v --teachers "$runs/$v/ppo/seed*/best" \
            --cache runs/distill/cache_$v --workers 2
        $py -m agents.training.distill student --variant $v --teachers "$runs/$v/ppo/seed*/best" \
            --cache runs/distill/cache_$v --init $runs/$v/ppo/seed0/best --out "$out"
    fi
done

# 3. the headroom tables (best constant on 1000 validation scenarios, oracle; the planner on the
#    first 60 test scenarios of the variants with ten seeds), two at once
headroom() {  # VARIANT PLAN_EPISODES
    [ -e results/headroom/$1.json ] || $py -m agents.benchmark.headroom --variants $1 \
        --episodes 1000 --validation-episodes 1000 --plan-episodes $2 --plan-every 4 \
        --json results/headroom/$1.json
}
headroom random 60 & headroom note 60 & wait
headroom strong 0 & headroom gusty 0 & wait

# 4. the benchmark of every variant: 1000 test scenarios, the constant chosen on 1000
bench() {  # VARIANT SET POLICIES...
    local v=$1 set=$2; shift 2
    [ -e results/benchmark/$set.json.gz ] || $py -m agents.benchmark --policies "$@" oracle \
        --scenarios $set --episodes 1000 --validation-episodes 1000 --workers 2 --no-progress \
        --json results/benchmark/$set.json.gz
}
bench random random-v2 "ppo:$runs/random/ppo/seed*/best" "ppo:$runs/random/ppo/seed*" \
    "ppo:runs/distill/random/seed0"
bench note note-v2 "ppo:$runs/note/ppo/seed*/best" "ppo:$runs/note/ppo/seed*" \
    "ppo:runs/distill/note/seed0"
bench strong strong-v2 "ppo:$runs/random/ppo/seed*/best" "ppo:$runs/strong/ppo/seed0/best"
bench gusty gusty-v2 "ppo:$runs/random/ppo/seed*/best" "ppo:$runs/gusty/ppo/seed0/best"

# 5. the shipped policies (agents/pretrained/) and their cards
[ -e agents/pretrained/ppo/seed0/card.json ] || $py scripts/make_pretrained.py

# 6. the training records (configs, results, validation histories; no models) and the documents
$py scripts/results_doc.py --copy-runs $runs --figures
