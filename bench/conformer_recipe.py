"""Choose the Conformer's recipe by inner validation: never on the folds it is scored on.

Run by hand, on ``features.npz`` files the pipeline already wrote (nothing is re-preprocessed):

    nice -n 10 ./e2h-env python bench/conformer_recipe.py --out /tmp/recipe \\
        --dataset feet results_feet/eeg/sub-001/features.npz my_eeg_feet.yaml 24 \\
        --dataset synth01 results/eeg/sub-01/features.npz config.yaml 6,24 \\
        [--recipes recipes.yaml] [--inner-folds 4] [--outer]

Per dataset and vocabulary the pipeline's own outer folds are made (``decoder.split``,
``n_folds``, the config's seed, exactly as ``e2h decode train``). For each outer fold, each
candidate recipe (a named override of the ``decoder`` section) is cross-validated *inside the
outer fold's training trials* (``--inner-folds`` stratified folds by trial, its own validation
carved from the inner training part as the recipe says); the outer test trials are never seen.
The recipe with the highest inner top-1, averaged over every (dataset, vocabulary, outer
fold), is the choice. With ``--outer`` the outer (pipeline) top-1 of every recipe is printed
too, *after* the choice, for the record; it does not enter the choice.

Writes ``inner.tsv`` (dataset, vocab, recipe, outer_fold, inner_top1, n_trials), ``outer.tsv``
(with ``--outer``) and ``choice.json`` under ``--out``; reruns reuse rows already in
``inner.tsv`` (a checkpoint, so a long sweep can be stopped and resumed).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch
import yaml

from e2h.config import deep_merge, load_config
from e2h.decode.feature_set import FeatureSet
from e2h.decode.settings import DecoderSettings
from e2h.decode.splits import make_folds
from e2h.decode.train import run_cross_validation, select_vocab
from e2h.settings import from_config

# Candidate recipes: overrides of the `decoder` section on top of the dataset's config.
RECIPES: dict[str, dict[str, Any]] = {
    "current": {},
}


def accuracy(predictions: pd.DataFrame) -> float:
    return float((predictions["true"] == predictions["predicted"]).mean())


def settings_for(config: dict, recipe: dict) -> DecoderSettings:
    return from_config(DecoderSettings, deep_merge(config, {"decoder": recipe}))


def vocab_subset(features: FeatureSet, vocab: str, subset6) -> FeatureSet:
    keep, _ = select_vocab(features, vocab, subset6)
    return features.subset(keep)


def inner_rows(name: str, features: FeatureSet, config: dict, vocab: str,
               recipes: dict[str, dict], inner_folds: int, done: set) -> list[dict]:
    """Inner-CV top-1 of every recipe inside every outer fold's training trials."""
    subset6 = config["vocabulary"]["subset6"]
    part = vocab_subset(features, vocab, subset6)
    base = settings_for(config, {})
    seed = int(config["seed"])
    outer = make_folds(part.y, part.session, base.n_folds, base.split, base.val_fraction, seed)
    rows = []
    for fold in outer:
        training = part.subset(np.sort(np.concatenate([fold.train, fold.val])))
        for recipe_name, recipe in recipes.items():
            key = (name, vocab, recipe_name, fold.index)
            if key in done:
                continue
            settings = settings_for(config, recipe)
            inner = dataclasses.replace(settings, split="trial", n_folds=inner_folds)
            started = time.perf_counter()
            result = run_cross_validation(training, "conformer", "24", inner, subset6=subset6,
                                          seed=seed + 7919 * (fold.index + 1))
            rows.append({"dataset": name, "vocab": vocab, "recipe": recipe_name,
                         "outer_fold": fold.index, "inner_top1": accuracy(result.predictions),
                         "n_trials": len(training.y),
                         "seconds": round(time.perf_counter() - started, 1)})
            print(f"{name} vocab {vocab} outer fold {fold.index} {recipe_name}: inner top-1 "
                  f"{rows[-1]['inner_top1']:.3f} ({rows[-1]['seconds']} s)", flush=True)
    return rows


def outer_rows(name: str, features: FeatureSet, config: dict, vocab: str,
               recipes: dict[str, dict]) -> list[dict]:
    """The pipeline's held-out top-1 of every recipe (for the record, after the choice)."""
    rows = []
    for recipe_name, recipe in recipes.items():
        result = run_cross_validation(features, "conformer", vocab, settings_for(config, recipe),
                                      subset6=config["vocabulary"]["subset6"],
                                      seed=int(config["seed"]))
        rows.append({"dataset": name, "vocab": vocab, "recipe": recipe_name,
                     "outer_top1": accuracy(result.predictions)})
        print(f"{name} vocab {vocab} {recipe_name}: outer top-1 {rows[-1]['outer_top1']:.3f}",
              flush=True)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--dataset", nargs=4, action="append", required=True,
                        metavar=("NAME", "FEATURES", "CONFIG", "VOCABS"))
    parser.add_argument("--recipes", type=Path, help="YAML: name → decoder-section override")
    parser.add_argument("--inner-folds", type=int, default=4)
    parser.add_argument("--outer", action="store_true")
    args = parser.parse_args()
    torch.set_num_threads(1)
    recipes = yaml.safe_load(args.recipes.read_text()) if args.recipes else RECIPES
    args.out.mkdir(parents=True, exist_ok=True)
    inner_path = args.out / "inner.tsv"
    previous = (pd.read_csv(inner_path, sep="\t", dtype={"vocab": str})
                if inner_path.exists() else pd.DataFrame())
    done = {tuple(r) for r in previous[["dataset", "vocab", "recipe", "outer_fold"]]
            .itertuples(index=False)} if len(previous) else set()
    rows = previous.to_dict("records")
    datasets = []
    for name, features_path, config_path, vocabs in args.dataset:
        config = load_config(Path(config_path))
        features = FeatureSet.load(features_path)
        datasets.append((name, features, config, vocabs.split(",")))
        for vocab in vocabs.split(","):
            rows += inner_rows(name, features, config, vocab, recipes, args.inner_folds, done)
            pd.DataFrame(rows).to_csv(inner_path, sep="\t", index=False, float_format="%.4f")
    table = pd.DataFrame(rows)
    table = table[table["recipe"].isin(list(recipes))]
    by_cell = table.groupby(["recipe", "dataset", "vocab"])["inner_top1"].mean().unstack(
        ["dataset", "vocab"])
    by_cell["mean"] = table.groupby("recipe")["inner_top1"].mean()
    print(by_cell.sort_values("mean", ascending=False).to_string(float_format="%.3f"))
    choice = str(by_cell["mean"].idxmax())
    (args.out / "choice.json").write_text(json.dumps(
        {"choice": choice, "recipe": recipes[choice],
         "inner_mean": {k: float(v) for k, v in by_cell["mean"].items()}}, indent=2))
    print(f"chosen by inner validation: {choice} = {recipes[choice]}")
    if args.outer:
        outer = [row for name, features, config, vocabs in datasets for vocab in vocabs
                 for row in outer_rows(name, features, config, vocab, recipes)]
        pd.DataFrame(outer).to_csv(args.out / "outer.tsv", sep="\t", index=False,
                                   float_format="%.4f")


if __name__ == "__main__":
    main()
