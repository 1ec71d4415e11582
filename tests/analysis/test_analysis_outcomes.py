"""Outcomes of runs without evaluations: every such run enters at the floor, however many there are."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ablate_rl.analysis.outcomes import _padding


def test_runs_without_evaluations_are_padded_even_past_a_small_categorical_code_range():
    names = [f"s/r{i}" for i in range(200)]  # over 127 categories: int8 codes would overflow
    dtype = pd.CategoricalDtype(names)
    runs = pd.DataFrame(
        {"run": pd.Series(names, dtype=dtype), "study": "s", "arm": "a", "algo": "td3", "env": "e", "seed": range(200)}
    )
    evals = pd.DataFrame({"run": pd.Series([], dtype=dtype), "step": pd.Series([], dtype=float)})
    padded = _padding(runs, evals, np.array([0.0, 10.0]), "return_mean", 0.0)
    assert len(padded) == 200 * 2 and set(padded["return_mean"]) == {0.0}
