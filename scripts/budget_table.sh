#!/usr/bin/env bash
# Budget-matched comparison of the search strategies (docs/tune.md, "Strategies"): for each
# episode budget and seed, random search, successive halving and CMA-ES each pick a winner on
# the standard fields of the seed; the winner is then re-scored on HELDOUT fields of another
# seed (fields the search never saw). Prints one markdown row per (budget, strategy) with the
# mean over the seeds of the held-out success rate and mean Reward over successful episodes.
#
#   scripts/budget_table.sh                          # budgets 16384 65536, seeds 1 2 3
#   BUDGETS="16384 65536 262144" SEEDS="$(seq 1 10)" scripts/budget_table.sh
#   WORK=runs/budget scripts/budget_table.sh        # keep the runs; a rerun reuses finished ones
#
# Random and CMA-ES fly C candidates on F=16 fields (C = budget / 16); halving races
# N = budget / 16.25 candidates over 64 fields (eta 2, first block 4: rounds N x 4, N/2 x 8,
# N/4 x 16, N/8 x 32, N/16 x 4), which spends the same budget within 1 %.
set -euo pipefail
BIN=${BIN:-swarmfield}
BUDGETS=${BUDGETS:-16384 65536}
SEEDS=${SEEDS:-1 2 3}
HELDOUT=${HELDOUT:-256}
WORK=${WORK:-$(mktemp -d)}
THREADS=${THREADS:-$(nproc)}

best_weights() { # best.toml -> wp,wv,wc
  awk -F' = ' '/^wp/{p=$2}/^wv/{v=$2}/^wc/{c=$2}END{print p","v","c}' "$1"
}
heldout() { # wp,wv,wc seed -> "success_rate mean_reward_success"
  local d="$WORK/held-$RANDOM$RANDOM"
  "$BIN" sweep --candidates 1 --include "$1" --fields "$HELDOUT" --seed "$((1000000 + $2))" \
    --backend cpu --threads "$THREADS" -q --out "$d" >/dev/null
  awk -F, 'NR==2{print $11, $15}' "$d/candidates.csv"
}

echo "| budget (episodes) | strategy | episodes flown | held-out success (mean over seeds) | held-out mean Reward of successes | seeds |"
echo "|---|---|---|---|---|---|"
for B in $BUDGETS; do
  for S in random halving cmaes; do
    succ=0; rew=0; n=0; flown=0
    for seed in $SEEDS; do
      out="$WORK/$B-$S-$seed"
      # A finished run (its best.toml is written last) is reused; an unfinished one is redone.
      if [ ! -f "$out/best.toml" ]; then
        rm -rf "$out"
        case $S in
          random) "$BIN" sweep --candidates $((B / 16)) --fields 16 --seed "$seed" \
                    --backend cpu --threads "$THREADS" -q --out "$out" >/dev/null ;;
          halving) "$BIN" sweep --strategy halving --eta 2 --first-block 4 --candidates $((B * 4 / 65)) \
                     --fields 64 --seed "$seed" --backend cpu --threads "$THREADS" -q --out "$out" >/dev/null ;;
          cmaes) "$BIN" sweep --strategy cmaes --candidates $((B / 16)) --fields 16 --seed "$seed" \
                   --backend cpu --threads "$THREADS" -q --out "$out" >/dev/null ;;
        esac
      fi
      case $S in
        random) e=$B ;;
        *) e=$(awk -F': ' '/"budget_episodes"/{gsub(",","",$2); print $2}' "$out/search.json") ;;
      esac
      read -r s r < <(heldout "$(best_weights "$out/best.toml")" "$seed")
      succ=$(awk -v a="$succ" -v b="$s" 'BEGIN{print a + b}')
      rew=$(awk -v a="$rew" -v b="${r:-nan}" 'BEGIN{print a + b}')
      flown=$e; n=$((n + 1))
    done
    awk -v B="$B" -v S="$S" -v e="$flown" -v s="$succ" -v r="$rew" -v n="$n" \
      'BEGIN{printf "| %d | %s | %d | %.4f | %.4f | %d |\n", B, S, e, s / n, r / n, n}'
  done
done
