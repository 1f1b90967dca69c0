"""Tune the consensus weights (wp, wv) with Optuna on a batch of random fields.

Each trial is scored on the same fields (common random numbers, as `swarmfield sweep` does):
candidates are ranked by success rate first, then by the mean Reward of the successful
episodes. Trials are asked for in batches and flown in one `evaluate` call, so the CPU (or a
GPU) sees many episodes at once. TPE is compared with a quasi-Monte Carlo sampler (Sobol), the
closest Optuna has to the paper's random search.

    pip install optuna scipy    # scipy: QMCSampler
    python python/examples/optuna_tune.py [--trials 64] [--batch 16] [--fields 16]
"""

import argparse

import numpy as np
import optuna

import swarmfield as sf

ARRIVED = sf.OUTCOMES.index("arrived")


def score(res: dict, c: int) -> float:
    """Success rate first, then mean Reward over the arrivals (the sweep's ranking), as one
    number: a Reward is negative and above -20 on these fields, so each arrival outweighs it."""
    ok = res["outcome"][c] == ARRIVED
    mean_reward = float(res["reward"][c][ok].mean()) if ok.any() else -20.0
    return 20.0 * float(ok.mean()) + mean_reward


def tune(sampler: optuna.samplers.BaseSampler, trials: int, batch: int, fields) -> optuna.Study:
    sc = sf.Scenario.paper()
    study = optuna.create_study(direction="maximize", sampler=sampler)
    wc = 0.5
    while len(study.trials) < trials:
        asked = [study.ask() for _ in range(min(batch, trials - len(study.trials)))]
        w = np.array([[t.suggest_float("wp", 0.5, 5.0), t.suggest_float("wv", 0.5, 10.0), wc]
                      for t in asked])
        res = sf.evaluate(sc, w, fields)
        for c, t in enumerate(asked):
            study.tell(t, score(res, c))
    return study


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=64)
    ap.add_argument("--batch", type=int, default=16)
    ap.add_argument("--fields", type=int, default=16)
    ap.add_argument("--seed", type=int, default=7)
    a = ap.parse_args()
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    fields = sf.random_fields(a.seed, a.fields)
    hjb = sf.evaluate(sf.Scenario.paper(), np.array([[2.0, 4.0, 0.5]]), fields)
    print(f"HJB weights (2, 4, 0.5): score {score(hjb, 0):.4f}")
    for name, sampler in [
        ("TPE", optuna.samplers.TPESampler(seed=a.seed)),
        ("QMC (Sobol)", optuna.samplers.QMCSampler(seed=a.seed, scramble=True)),
    ]:
        study = tune(sampler, a.trials, a.batch, fields)
        b = study.best_trial
        print(f"{name:12s} best score {b.value:.4f} at wp = {b.params['wp']:.3f}, "
              f"wv = {b.params['wv']:.3f} ({len(study.trials)} trials x {a.fields} fields)")


if __name__ == "__main__":
    main()
