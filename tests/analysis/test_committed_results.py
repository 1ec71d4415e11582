"""The committed reproduction is what its committed logs say: the claims table in
docs/figures/reproduction/ is the one the analysis rebuilds from results/reduced/ (the figures and
the other tables come from the same `make figures RUNS=results/reduced`)."""

from __future__ import annotations

from pathlib import Path

from ablate_rl.analysis.__main__ import DEFAULT_CLAIMS
from ablate_rl.analysis.claims import load_claims
from ablate_rl.analysis.load import load_runs
from ablate_rl.analysis.verdicts import write_claims

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "results" / "reduced"
COMMITTED = ROOT / "docs" / "figures" / "reproduction"


def test_the_committed_claims_table_is_rebuilt_from_the_committed_results(tmp_path):
    runset = load_runs(RESULTS, use_cache=False)
    claims, settings = load_claims(DEFAULT_CLAIMS)
    write_claims(runset, claims, settings, tmp_path, search=[COMMITTED], use_cache=False)
    rebuilt = (tmp_path / "claims.csv").read_text()
    assert rebuilt == (COMMITTED / "claims.csv").read_text(), (
        "docs/figures/reproduction/claims.csv differs from what results/reduced/ gives: "
        "rebuild it with `make figures RUNS=results/reduced` and commit both"
    )
