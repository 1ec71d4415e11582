import os

os.environ.setdefault("MUJOCO_GL", "disable")

import pytest  # noqa: E402
import torch  # noqa: E402

torch.set_num_threads(1)


@pytest.fixture
def tmp_runs(tmp_path, monkeypatch):
    """A scratch working directory so runs/ lands in a temp folder."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.fixture
def scratch_sweep(tmp_runs):
    """Writes study files into the user's config folder (conf/sweep/ of a scratch working directory)."""
    from ablate_rl.study import USER_CONF

    def write(name: str, text: str) -> str:
        path = tmp_runs / USER_CONF / "sweep" / f"{name}.yaml"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        return name

    return write
