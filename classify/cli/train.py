"""``frbd train``: fit a classifier on a simulated dataset and write the model file."""

from __future__ import annotations

import time
from pathlib import Path

import click

from frbd_data.cli import echo_json
from frbd_data.errors import FrbdError, check_output_path


@click.command("train")
@click.argument("name")
@click.argument("dataset", type=click.Path(path_type=Path))
@click.option(
    "--out",
    type=click.Path(path_type=Path, dir_okay=False),
    required=True,
    help="Model file to write: .skops (rules and the feature models) or .safetensors (the CNNs).",
)
@click.option("--window-s", type=float, default=1.0, show_default=True, help="Window in s.")
@click.option(
    "--param",
    "params",
    multiple=True,
    metavar="KEY=VALUE",
    help="Classifier setting (value read as YAML), e.g. --param max_depth=3; repeatable.",
)
@click.option("--overwrite", is_flag=True, help="Replace an existing model file.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def train(name, dataset, out, window_s, params, overwrite, as_json):
    """Train classifier NAME (tree, logistic, forest, svm, hybrid, mlp, cnn_raw, cnn_envelope; rules
    learns nothing) on the labelled signals of DATASET, a folder written by ``frbd sweep``, and
    write it to --out: a skops file (.skops) for the scikit-learn models, a safetensors file
    (.safetensors) for the CNNs, with the metadata as JSON; both load without running code.

    Prints the training size, time, per-class counts, training accuracy and what the model
    learned (the tree's rules, the logistic coefficients with feature names ...).
    """
    import numpy as np

    from classify.features.windowing import dataset_windows
    from classify.models.classifiers import make_model, save_model

    check_output_path(out, overwrite, "model file")
    kw = _parse_params(params)
    model = make_model(name, **kw)
    from classify.models.classifiers import model_suffix

    if Path(out).suffix.lower() != model_suffix(model):
        raise FrbdError(
            f"--out '{out}': a {model.name} model is saved as a {model_suffix(model)} file, "
            f"not '{Path(out).suffix or '(no extension)'}'"
        )
    t0 = time.perf_counter()
    w = dataset_windows(dataset, window_s)
    t_read = time.perf_counter() - t0
    model.fit(w)
    t_fit = time.perf_counter() - t0 - t_read
    acc = (getattr(model, "training_", None) or {}).get("train_accuracy")
    if acc is None:
        acc = float(np.mean(model.predict(w) == w.y))
    info = {
        "dataset": str(dataset),
        "window_s": float(window_s),
        "n_signals": int(w.meta["recording_id"].nunique()),
        "train_accuracy": acc,
    }
    save_model(model, out, overwrite=overwrite, training=info)
    wall = time.perf_counter() - t0
    counts = {str(k): int(v) for k, v in w.meta["fault_type"].value_counts().sort_index().items()}
    summary = {
        "classifier": model.name,
        "params": {k: (list(v) if isinstance(v, tuple) else v) for k, v in model.get_params().items()},
        "dataset": str(dataset),
        "out": str(out),
        "n_signals": info["n_signals"],
        "n_windows": len(w),
        "window_samples": w.window,
        "window_s": float(window_s),
        "class_counts": counts,
        "train_accuracy": acc,
        "read_time_s": t_read,
        "fit_time_s": t_fit,
        "wall_time_s": wall,
        "explain": model.explain(),
    }
    if as_json:
        echo_json(summary)
        return
    click.echo(
        f"{model.name}: {len(w)} windows of {window_s:g} s ({w.window} samples) from {info['n_signals']} "
        f"signals of {dataset}"
    )
    click.echo("classes: " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    click.echo(f"training accuracy: {acc:.3f} (windows)")
    click.echo(f"time: {wall:.1f} s ({t_read:.1f} s reading, {t_fit:.1f} s fitting)")
    click.echo(model.explain())
    click.echo(f"model: {out}")


def _parse_params(items) -> dict:
    """``KEY=VALUE`` strings into a dict, the values read as YAML (3 -> int, none -> None ...)."""
    import yaml

    out = {}
    for item in items:
        key, sep, value = str(item).partition("=")
        key = key.strip()
        if not sep or not key:
            raise FrbdError(f"--param must be KEY=VALUE, got {item!r}")
        try:
            v = yaml.safe_load(value) if value.strip() else None
        except yaml.YAMLError:
            raise FrbdError(f"--param {key}: cannot read value {value!r}") from None
        if isinstance(v, str) and v.strip().lower() in ("none", "null"):
            v = None
        out[key] = v
    return out
