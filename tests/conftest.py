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
    """Writes study files into the user's config folder (user_conf/sweep/ of a scratch working directory)."""
    from ablate_rl.config.catalog import USER_CONF

    def write(name: str, text: str) -> str:
        path = tmp_runs / USER_CONF / "sweep" / f"{name}.yaml"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        return name

    return write


@pytest.fixture(autouse=True)
def _close_figures():
    """A test that draws a figure without saving it leaves it open; close every figure after each test."""
    yield
    import sys

    if "matplotlib.pyplot" in sys.modules:  # only where a test drew: importing pyplot costs time
        sys.modules["matplotlib.pyplot"].close("all")
