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
    assert namespace["pred"].mean_db.shape == (namespace["grid"].points.shape[0],)
    assert (namespace["einv"] > 0).all()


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
