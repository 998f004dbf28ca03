"""Helper functions of the workflow (kept apart from the rules, as Snakemake's linter asks)."""

import os
import re

from commaware.codegraph import script_closure


# Jobs that time one method against another (the channel comparisons against gstools, the large-campaign
# benchmark) take the 2 cores of the reference machine, so that no other job runs beside their timings
# ("a ratio measured while other jobs share the cores means nothing"); Snakemake caps it at --cores.  A
# fixed number: workflow.cores is undefined under an executor such as Slurm.
TIMING_THREADS = 2


def code_of(script):
    """The code input of a step that runs ``workflow/scripts/<script>``: the import closure of the commaware
    modules the script imports (imports inside functions and the packages' ``__init__`` included) and the data
    files in their directories, read from the sources with ``ast`` (``commaware.codegraph``). An edited module
    reruns exactly the rules whose closure holds it."""
    return script_closure(ROOT, os.path.join("workflow", "scripts", script))


def alt_names(names):
    """A regex alternation matching exactly one of ``names`` (nothing when empty)."""
    return "|".join(re.escape(n) for n in names) if names else "(?!x)x"


def campaign_files(name):
    """The canonical table and metadata of a campaign."""
    return {
        "csv": f"results/channel/campaigns/{name}.csv",
        "meta": f"results/channel/campaigns/{name}.yaml",
    }


def dataset_files(real_root, dataset):
    """Every file of a real dataset folder (the ingestion job's inputs)."""
    top = os.path.join(real_root, dataset)
    return sorted(os.path.join(dp, f) for dp, _, fs in os.walk(top) for f in fs)


def channel_figures(sim, tables, real, speed_curve=False):
    """The channel figures shown in the report: every simulated/table campaign, one link per real dataset, and
    (``speed_curve``) the time against training size of the comparisons with gstools."""
    figs = [{"path": "results/channel/figures/decomposition.png", "n_draws": 1,
             "caption": "Fig. 1.1-style decomposition of a simulated CNR (Fig. 3.8 parameters) along a path."}]
    shown = sim + tables + [links[0] for links in real.values() if links]
    for c in shown:
        draws = 1 if c in sim else 0  # a simulated campaign is one channel draw; measured data are fixed
        figs.append({"path": f"results/channel/figures/fit_{c}.png", "n_draws": draws,
                     "caption": f"{c}: path-loss scatter with the least-squares fit, and the empirical "
                                "shadowing correlation with the fitted exponentials (Lemma 1)."})
        figs.append({"path": f"results/channel/figures/map_{c}.png", "n_draws": draws,
                     "caption": f"{c}: predicted mean CNR and prediction standard deviation (Lemma 2, "
                                "Prob PL/SH) with the a priori samples (white) and the transmitter (red star)."})
    if speed_curve:
        figs.append({"path": "results/channel/figures/speed_curve.png", "n_draws": 0,
                     "caption": "The speed evidence: per fold of the real-data comparison (one panel per dataset) and "
                                "of the stress set, the declared method's and gstools' fit + prediction wall times "
                                "against the fold's training size, both timed by the same rule (every part of both "
                                "methods run channel.quality.timing_runs times, interleaved, the minimum kept); below, "
                                "the paired ratio time(gstools) / time(method) per training-size bin: median with its "
                                "seeded 95 % bootstrap interval, the band of 5-95 % of the folds, pairs per bin. "
                                "Table: benchmarks/channel/speed_by_size.csv (wall times)."})
    return figs


def recovery_designs(recovery):
    """The parameter-recovery designs: the claim design (``name``/``n_samples``/``spec``) first, then ``compare``."""
    main = {"name": recovery.get("name", "main"), "description": recovery.get("description", ""),
            "n_samples": recovery["n_samples"], "spec": recovery["spec"]}
    return [main, *recovery.get("compare", [])]



def draw_chunks(draws, per_job):
    """The draws cut into consecutive chunks of at most ``per_job`` (a stage's ``draws_per_job``), in order;
    every draw is in exactly one chunk."""
    if isinstance(per_job, bool) or not isinstance(per_job, int) or per_job < 1:
        raise ValueError(f"draws_per_job must be an integer >= 1, got {per_job!r}")
    draws = list(draws)
    return [draws[i : i + per_job] for i in range(0, len(draws), per_job)]


class DrawJob:
    """One job kind of a Monte Carlo fan-out, see draw_jobs()."""

    def __init__(self, base, pattern, draws):
        self.draws = draws  # the chunk's draws; None for one job per draw (the {draw} wildcard)
        if draws is None:
            self.name, self.tag, self.output = base, "{draw}", [pattern]
        else:
            self.name, self.tag = f"{base}s_{draws[0]}_{draws[-1]}", f"{draws[0]}-{draws[-1]}"
            self.output = [pattern.replace("{draw}", str(d)) for d in draws]

    def draws_param(self):
        """The ``draws`` param, the draws a job computes in order: the chunk, or the draw of the wildcard."""
        return list(self.draws) if self.draws is not None else (lambda wc: [int(wc.draw)])


def draw_jobs(base, pattern, draws, per_job):
    """The jobs of a Monte Carlo fan-out whose per-draw files are ``pattern`` (with a ``{draw}`` wildcard;
    other wildcards are kept), one Snakemake rule per item.

    ``per_job`` 1 gives one rule named ``base`` over the ``{draw}`` wildcard, one job per draw, which is what a
    cluster wants (rule name, job arrays, groups, log and benchmark names as ever). ``per_job`` > 1 gives one
    rule per chunk of draw_chunks(), named ``<base>s_<first>_<last>``, its log and benchmark tagged
    ``<first>-<last>``: one job computes the chunk's draws one after the other and writes the same per-draw
    files, paying the interpreter start-up and imports once per chunk.
    """
    chunks = draw_chunks(draws, per_job)
    if per_job == 1:
        return [DrawJob(base, pattern, None)]
    return [DrawJob(base, pattern, chunk) for chunk in chunks]
