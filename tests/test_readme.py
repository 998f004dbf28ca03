"""The README's commands and library example stay true."""

import re

from conftest import REPO


def _blocks(lang=""):
    text = (REPO / "README.md").read_text()
    return re.findall(rf"```{lang}\n(.*?)```", text, flags=re.S)


def test_first_block_is_the_two_commands():
    first = _blocks()[0].strip().splitlines()
    assert len(first) == 2
    # a virtual environment first: Debian's own Python refuses a bare pip install (PEP 668)
    assert first[0].startswith("python3 -m venv .venv && .venv/bin/pip install -r environment.lock")
    assert first[0].endswith(".venv/bin/snakemake --cores 2 all")
    assert first[1] == ".venv/bin/python -m pytest"


def test_ci_runs_the_readme_commands():
    ci = (REPO / ".ci" / "run").read_text()
    first = _blocks()[0].strip().splitlines()
    assert first[0] in ci  # the CI may append --configfile config/ci.yaml to the same command
    assert "\n" + first[1] + "\n" in ci + "\n"


def test_library_example_runs(monkeypatch):
    import matplotlib

    matplotlib.use("Agg")
    monkeypatch.chdir(REPO)
    code = _blocks("python")[0]
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)  # noqa: S102
    import numpy as np

    pred, grid, fit, einv = namespace["pred"], namespace["grid"], namespace["fit"], namespace["einv"]
    p = fit.params
    assert pred.mean_db.shape == pred.var_db.shape == (grid.points.shape[0],)
    # (2.3): the variance of a new measurement lies between the multipath variance (never conditioned
    # away) and the prior variance xi² + rho² (conditioning on samples can only reduce it)
    assert np.all(pred.var_db >= p.rho2_db * (1 - 1e-9)), pred.var_db.min()
    assert np.all(pred.var_db <= (p.xi2_db + p.rho2_db) * (1 + 1e-9)), pred.var_db.max()
    # ... and it is reduced near the samples: the grid point nearest a sample is far below the prior
    assert pred.var_db.min() < 0.5 * (p.xi2_db + p.rho2_db)
    # (2.13): E{1/Upsilon} of a log-normal CNR, closed form
    k = np.log(10.0) / 10.0
    assert np.allclose(einv, np.exp(0.5 * k**2 * pred.var_db - k * pred.mean_db), rtol=1e-10)
    # the example was simulated with beta = 3 m and xi = 4 dB (data/example/example.yaml)
    assert 1.5 <= p.beta_m <= 6.0 and 8.0 <= p.xi2_db <= 32.0, p


def test_plan_example_runs(monkeypatch):
    """The "plan on your own data" example: all four planners on the example campaign."""
    import matplotlib

    matplotlib.use("Agg")
    monkeypatch.chdir(REPO)
    code = _blocks("python")[1]
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)  # noqa: S102
    assert namespace["maps"]["ap1"].unit == "1/W" and namespace["maps"]["ap1"].source_unit == "1/mW"
    assert namespace["relay"].ber <= namespace["relay"].ber_straight
    drive = namespace["drive"]
    assert drive.status == "optimal" and drive.energies()["total_j"] <= drive.energies(drive.no_planning)["total_j"]
    assert namespace["visit"].status == "optimal"
    assert namespace["collect"].plan.total_j <= namespace["collect"].no_clustering.total_j
