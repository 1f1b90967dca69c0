"""Tune the consensus weights (wp, wv) with Optuna on a batch of random fields.

Each trial is scored on the same training fields (common random numbers, as `swarmfield sweep`
does) with the sweep's ranking as one number (see `score`). Trials are asked for in batches and
flown in one `evaluate` call, so the CPU (or a GPU) sees many episodes at once. TPE is compared
with a quasi-Monte Carlo sampler (Sobol), the closest Optuna has to the paper's random search.
Every winner, and the HJB weights, is then flown on held-out fields it was not tuned on; the
winner with the best training score (chosen before the held-out fields are seen, so their
numbers stay an honest estimate) is written as a weights file the CLI reads
(`swarmfield run --weights best.toml`).

    pip install optuna scipy    # scipy: QMCSampler
    python python/examples/optuna_tune.py [--scenario FILE] [--trials 64] [--batch 16]
        [--fields 16] [--holdout 32] [--out best.toml]
"""

import argparse

import numpy as np
import optuna

import swarmfield as sf

ARRIVED = sf.OUTCOMES.index("arrived")

# A Reward (docs/model.md section 5) is negative and above -20 on these fields, so one more
# arrival outweighs any difference of Reward: the score orders by success first, as the sweep.
ARRIVAL_WEIGHT = 20.0

SCORE_MEANING = (
    f"score = {ARRIVAL_WEIGHT:g} x success rate + mean Reward of the arrivals "
    f"(-{ARRIVAL_WEIGHT:g} without any): higher is better; success decides first, then the "
    "Reward, which rewards a short mission and a tight formation"
)


def score(res: dict, c: int) -> float:
    """The sweep's ranking of candidate `c` as one number (see SCORE_MEANING)."""
    ok = res["outcome"][c] == ARRIVED
    mean_reward = float(res["reward"][c][ok].mean()) if ok.any() else -ARRIVAL_WEIGHT
    return ARRIVAL_WEIGHT * float(ok.mean()) + mean_reward


def tune(sc, sampler: optuna.samplers.BaseSampler, trials: int, batch: int, fields) -> optuna.Study:
    study = optuna.create_study(direction="maximize", sampler=sampler)
    wc = sc.weights[2]
    while len(study.trials) < trials:
        asked = [study.ask() for _ in range(min(batch, trials - len(study.trials)))]
        w = np.array([[t.suggest_float("wp", 0.5, 5.0), t.suggest_float("wv", 0.5, 10.0), wc]
                      for t in asked])
        res = sf.evaluate(sc, w, fields)
        for c, t in enumerate(asked):
            study.tell(t, score(res, c))
    return study


def held_out(sc, w, fields) -> tuple:
    """(success rate, score) of the weights `w` (wp, wv, wc) on `fields`."""
    res = sf.evaluate(sc, np.array([w]), fields)
    return float((res["outcome"][0] == ARRIVED).mean()), score(res, 0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", help="scenario file (default: the paper scenario)")
    ap.add_argument("--trials", type=int, default=64)
    ap.add_argument("--batch", type=int, default=16)
    ap.add_argument("--fields", type=int, default=16, help="training fields")
    ap.add_argument("--holdout", type=int, default=32, help="held-out fields for the report")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--out", default="best.toml", help="weights file of the best training winner")
    a = ap.parse_args()
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sc = sf.Scenario.from_toml(a.scenario) if a.scenario else sf.Scenario.paper()
    # Fields 0..F train, F..F+H are held out: the same generator, fields the tuner never saw.
    every = sf.random_fields(a.seed, a.fields + a.holdout, scenario=sc)
    train, test = every[: a.fields], every[a.fields:]
    print(f"{sc.name}: {a.fields} training and {a.holdout} held-out fields (seed {a.seed})")
    print(SCORE_MEANING)
    rows = [("HJB weights", (2.0, 4.0, 0.5), None)]
    for name, sampler in [
        ("TPE", optuna.samplers.TPESampler(seed=a.seed)),
        ("QMC (Sobol)", optuna.samplers.QMCSampler(seed=a.seed, scramble=True)),
    ]:
        study = tune(sc, sampler, a.trials, a.batch, train)
        b = study.best_trial
        print(f"{name:12s} best training score {b.value:.4f} at wp = {b.params['wp']:.3f}, "
              f"wv = {b.params['wv']:.3f} ({len(study.trials)} trials x {a.fields} fields)")
        rows.append((name, (b.params["wp"], b.params["wv"], sc.weights[2]), b.value))
    print(f"held out ({a.holdout} fields):")
    held = {}
    for name, w, _ in rows:
        rate, s = held_out(sc, w, test)
        held[name] = s
        print(f"  {name:12s} success {100 * rate:5.1f} %, score {s:.4f} "
              f"(wp = {w[0]:.3f}, wv = {w[1]:.3f}, wc = {w[2]:.3f})")
    _, name, w = max((t, n, w) for n, w, t in rows if t is not None)
    with open(a.out, "w") as f:
        f.write(f"# {name}'s winner on {a.fields} training fields of seed {a.seed} ({sc.name}); "
                f"held-out score {held[name]:.4f} on {a.holdout} more\n")
        f.write(f"[controller]\nwp = {w[0]!r}\nwv = {w[1]!r}\nwc = {w[2]!r}\n")
    print(f"wrote {a.out} ({name}'s winner): swarmfield run --weights {a.out}")


if __name__ == "__main__":
    main()
