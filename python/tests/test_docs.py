"""The notebook in docs/PYTHON.md runs as written."""

import re
import sys
import types

import pytest

from conftest import REPOSITORY


def python_cells(markdown):
    return re.findall(r"```python\n(.*?)```", markdown, flags=re.DOTALL)


class _Recorder:
    """Stands in for matplotlib.pyplot (or anything it returns) without it:
    every attribute is a callable returning another recorder."""

    def __getattr__(self, name):
        return _Recorder()

    def __call__(self, *args, **kwargs):
        if args and isinstance(args[0], int) and len(args) >= 2:
            # plt.subplots(rows, columns): a figure and that many axes.
            return _Recorder(), [_Recorder() for _ in range(args[0] * args[1])]
        return _Recorder()


@pytest.fixture
def pyplot(monkeypatch):
    try:
        import matplotlib

        matplotlib.use("Agg")
    except ImportError:
        module = types.ModuleType("matplotlib")
        module.pyplot = _Recorder()
        monkeypatch.setitem(sys.modules, "matplotlib", module)
        monkeypatch.setitem(sys.modules, "matplotlib.pyplot", module.pyplot)


def test_the_python_guide_runs(pyplot, tmp_path, monkeypatch, capsys):
    cells = python_cells((REPOSITORY / "docs" / "PYTHON.md").read_text())
    assert len(cells) >= 3
    monkeypatch.chdir(tmp_path)
    namespace = {}
    for cell in cells:
        exec(compile(cell, "docs/PYTHON.md", "exec"), namespace)
    printed = capsys.readouterr().out
    assert "(120, 160, 3) float32" in printed
    # The noise falls as the sample count grows.
    rmse = [float(x) for x in re.findall(r"RMSE (\d+\.\d+)", printed)]
    assert len(rmse) == 4 and rmse == sorted(rmse, reverse=True)
    assert (tmp_path / "soft-shadows.png").exists()
