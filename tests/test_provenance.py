"""What status.json records when an attempt starts (``ablate_rl.run.provenance``)."""

from __future__ import annotations

from ablate_rl import __version__
from ablate_rl.config import contract as C
from ablate_rl.run.provenance import attempt_history, starting_status


def test_a_status_from_before_the_history_becomes_its_one_attempt():
    old = {"attempts": 2, "version": "0.1", "git_rev": "abc1234", "resumed_from": 400, "step": 900}
    old |= {"state": "interrupted", "started": 5.0, "host": "h", "versions": {"torch": "2.0"}}
    assert attempt_history(old) == [
        {
            "attempt": 2,
            "version": "0.1",
            "git_rev": "abc1234",
            "versions": {"torch": "2.0"},
            "from_step": 400,
            "to_step": 900,
            "state": "interrupted",
            "started": 5.0,
            "host": "h",
            "notes": [],
        }
    ]
    assert attempt_history(None) == [] and attempt_history({"history": [{"attempt": 1}, "junk"]}) == [{"attempt": 1}]


def test_a_resumed_attempt_counts_on_and_appends_to_the_history():
    previous = {"attempts": 1, "history": [{"attempt": 1, "from_step": 0, "to_step": 300}]}
    status = starting_status(1000, "h4sh", previous, 300, ["a note"])
    assert (status["state"], status["step"], status["steps"], status["resumed_from"]) == (C.RUNNING, 300, 1000, 300)
    assert status["attempts"] == 2 and status["config_hash"] == "h4sh" and status["version"] == __version__
    first, new = status["history"]
    assert first == previous["history"][0]
    assert (new["attempt"], new["from_step"], new["to_step"], new["notes"]) == (2, 300, 300, ["a note"])
    assert (new["git_rev"], new["host"], new["started"]) == (status["git_rev"], status["host"], status["started"])
    fresh = starting_status(1000, "h4sh", None, 0, [])
    assert fresh["attempts"] == 1 and fresh["resumed_from"] is None and len(fresh["history"]) == 1
