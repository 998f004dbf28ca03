import json

import numpy as np
import pytest

from commaware import io


def test_atomic_path_leaves_nothing_on_failure(tmp_path):
    target = tmp_path / "out.json"
    with pytest.raises(RuntimeError):
        with io.atomic_path(target) as tmp:
            tmp.write_text("partial")
            raise RuntimeError("boom")
    assert not target.exists()
    assert list(tmp_path.iterdir()) == []


def test_atomic_path_keeps_old_file_on_failure(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")
    with pytest.raises(ValueError):
        with io.atomic_path(target) as tmp:
            tmp.write_text("new")
            raise ValueError
    assert target.read_text() == "old"


def test_json_is_deterministic_and_converts_numpy(tmp_path):
    obj = {"b": np.float64(1.5), "a": np.arange(3), "c": np.nan, "d": (np.int64(2), np.bool_(True))}
    io.write_json(tmp_path / "1.json", obj)
    io.write_json(tmp_path / "2.json", dict(reversed(list(obj.items()))))
    assert (tmp_path / "1.json").read_bytes() == (tmp_path / "2.json").read_bytes()
    back = json.loads((tmp_path / "1.json").read_text())
    assert back == {"a": [0, 1, 2], "b": 1.5, "c": None, "d": [2, True]}


def test_npz_roundtrip_and_bytes_reproducible(tmp_path):
    a = np.random.default_rng(0).normal(size=(4, 5))
    io.write_npz(tmp_path / "x.npz", a=a, b=np.arange(3))
    first = (tmp_path / "x.npz").read_bytes()
    io.write_npz(tmp_path / "x.npz", b=np.arange(3), a=a)
    assert (tmp_path / "x.npz").read_bytes() == first
    back = io.read_npz(tmp_path / "x.npz")
    np.testing.assert_array_equal(back["a"], a)


def test_figures_are_byte_identical(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for name in ("a.png", "b.png", "a.svg", "b.svg"):
        fig, ax = plt.subplots()
        ax.plot([0, 1, 2], [1, 0, 1])
        io.save_figure(fig, tmp_path / name)
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()
    assert (tmp_path / "a.svg").read_bytes() == (tmp_path / "b.svg").read_bytes()
    png = (tmp_path / "a.png").read_bytes()
    assert png.startswith(b"\x89PNG\r\n\x1a\n") and len(png) > 1000
    svg = (tmp_path / "a.svg").read_text()
    assert "<dc:date>" not in svg  # no timestamp: that is what makes the bytes reproducible
    # a different figure gives different bytes (the identity above is not that of empty files)
    fig, ax = plt.subplots()
    ax.plot([0, 1, 2], [0, 1, 0])
    io.save_figure(fig, tmp_path / "c.png")
    assert (tmp_path / "c.png").read_bytes() != png


def test_artifacts_get_the_usual_file_mode(tmp_path):
    io.write_json(tmp_path / "m.json", {"a": 1})
    mode = (tmp_path / "m.json").stat().st_mode & 0o777
    assert mode & 0o044 == 0o044  # group/other readable (umask permitting), unlike mkstemp's 0600
