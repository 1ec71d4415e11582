"""The training loop's schedule predicates (``ablate_rl.run.schedule``) against hand-computed steps."""

from __future__ import annotations

from ablate_rl.run.schedule import Every, Until, next_multiple


def test_next_multiple():
    assert [next_multiple(s, 5) for s in (0, 1, 4, 5, 9, 10)] == [5, 5, 5, 10, 10, 15]
    assert next_multiple(56_000, 50_000) == 100_000


def test_until():
    until = Until(1000)
    assert until(0) and until(999) and not until(1000) and not until(1003)


def evaluations(every: Every, num_envs: int, until: int) -> list[int]:
    """The steps the loop evaluates at: due at the start of an iteration, then done."""
    done = []
    for step in range(0, until, num_envs):
        if every(step):
            done.append(step)
            every.passed(step)
    return done


def test_evaluations_come_at_the_first_step_at_or_after_each_multiple():
    # 3 envs: the step moves by 3; the first multiples of 3 at or after 0, 10000, 20000, 30000
    assert evaluations(Every(10_000, next=0), num_envs=3, until=30_001) == [0, 10_002, 20_001, 30_000]
    # a step that jumps over a whole interval does not evaluate twice
    assert evaluations(Every(4, next=0), num_envs=10, until=31) == [0, 10, 20, 30]


def checkpoints(every: Every, start: int, until: int, num_envs: int, episode: int) -> list[int]:
    """The steps the loop checkpoints at: due, and at an episode boundary (all envs' episodes
    end together, after ``episode`` steps each, i.e. every ``num_envs * episode`` env steps)."""
    done = []
    for step in range(start, until, num_envs):
        if step % (num_envs * episode) == 0 and every(step):
            done.append(step)
            every.passed(step)
    return done


def test_checkpoints_wait_for_the_next_episode_boundary():
    # PPO: 8 envs of 1000-step episodes end together every 8000 env steps; checkpoint.every=50000:
    # the first boundaries at or after 50000, 100000, 150000, 200000
    got = checkpoints(Every.after(0, 50_000), 0, 200_001, num_envs=8, episode=1000)
    assert got == [56_000, 104_000, 152_000, 200_000]


def test_a_resume_mid_interval_continues_the_uninterrupted_schedule():
    """Checkpointed at 56000 (due at 50000, taken at the boundary): the saved ``next`` is the one
    formula's, and the schedule from there equals the uninterrupted one's."""
    uninterrupted = checkpoints(Every.after(0, 50_000), 0, 200_001, num_envs=8, episode=1000)
    saved = Every.after(0, 50_000)
    checkpoints(saved, 0, 56_001, num_envs=8, episode=1000)
    assert saved.next == 100_000 == Every.after(56_000, 50_000).next
    resumed = checkpoints(Every(50_000, next=saved.next), 56_008, 200_001, num_envs=8, episode=1000)
    assert [56_000, *resumed] == uninterrupted
    # evaluations every 10000 (8 envs: every multiple is a step): saved next_eval 60000 at 56000
    evals = Every(10_000, next=0)
    evaluations(evals, num_envs=8, until=56_001)
    assert evals.next == 60_000
    assert evaluations(evals, num_envs=8, until=80_001) == [60_000, 70_000, 80_000]


def train_rows(every: Every, updates: range) -> list[int]:
    """The steps a train.csv row of means is written at, given the steps of the updates."""
    rows = []
    for step in updates:
        if every(step):
            rows.append(step)
            every.advance()
    return rows


def test_train_rows_come_once_per_interval():
    # off-policy: an update every 5 env steps from learning_starts=1000, log.train_every=1000
    assert train_rows(Every.after(0, 1000), range(1000, 3001, 5)) == [1000, 2000, 3000]
    # PPO: an update every 2048 steps, log.train_every=3000: a row at the first update past each multiple
    assert train_rows(Every.after(0, 3000), range(2048, 12_289, 2048)) == [4096, 6144, 10_240, 12_288]


def test_train_rows_catch_up_on_intervals_before_the_first_update():
    """A first update after several intervals (warmup_steps=10000, train_every=1000) is followed by
    one row per update until each of the ten intervals up to it had its row."""
    rows = train_rows(Every.after(0, 1000), range(10_000, 12_001, 5))
    assert rows == [10_000 + 5 * k for k in range(10)] + [11_000, 12_000]


def test_train_rows_after_a_resume_start_at_the_next_multiple():
    assert Every.after(56_003, 1000).next == 57_000
    assert train_rows(Every.after(56_003, 1000), range(56_005, 58_001, 5)) == [57_000, 58_000]
