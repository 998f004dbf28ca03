"""Channel stage (ch. 2.1, 3.1): ingest -> fit (Lemma 1, likelihood) -> predict (Lemma 2) -> quality -> claims."""

import re

from commaware.channel import adapters as _adapters
from commaware.channel.stress import STRESS_NAMES as _STRESS_NAMES, stress_draws as _stress_draws

CH = config["channel"]
SIM = sorted(CH["simulated"])
TABLES = sorted(CH.get("tables", {}))
REAL_ROOT = os.path.normpath(os.path.join(ROOT, CH["real"]["root"]))
REAL_PRESENT = bool(CH["real"].get("enabled", True)) and os.path.isdir(REAL_ROOT)
_LINK_LISTERS = {
    "danis_ble_tetam": lambda root: _adapters.danis_link_ids(root),
    "powder_frs_outdoor": lambda root: _adapters.powder_link_ids(root, min_samples=CH["real"]["min_samples"]),
}
REAL = {}
if REAL_PRESENT:
    for _ds in CH["real"]["datasets"]:
        if os.path.isdir(os.path.join(REAL_ROOT, _ds)):
            REAL[_ds] = sorted(_LINK_LISTERS[_ds](os.path.join(REAL_ROOT, _ds)))
REAL_LINKS = sorted(link for links in REAL.values() for link in links)
CAMPAIGNS = SIM + TABLES + REAL_LINKS
# user campaigns get the same blocked / random hold-out comparison as the real datasets
TABLE_QUALITY = TABLES if CH["quality"].get("tables", True) else []
# the stress set of simulated campaigns (commaware.channel.stress): one job per campaign x seed, each
# campaign drawn `seeds` times or more, until each scheme pools `min_heldout_values` held-out values
STRESS = CH.get("stress", {})
STRESS_JOBS = (
    [
        f"{n}_s{s}"
        for n in STRESS.get("names", _STRESS_NAMES)
        for s in range(
            _stress_draws(
                n,
                int(STRESS.get("seeds", 1)),
                scale=float(STRESS.get("scale", 1.0)),
                max_cv_points=STRESS.get("max_cv_points"),
                min_heldout_values=int(STRESS.get("min_heldout_values", 0)),
            )
        )
    ]
    if STRESS.get("enabled", False)
    else []
)
# the real-data comparison against gstools: the first channel.quality.links_per_dataset links of every real
# dataset in sorted link order (null: every link)
_QUALITY_N = CH["quality"].get("links_per_dataset")
QUALITY_LINKS = {ds: links if _QUALITY_N is None else links[: int(_QUALITY_N)] for ds, links in REAL.items()}
# the busy-machine rerun of the real-data comparison: the first links of those (sorted order), so every loaded
# fold has its quiet twin
LOAD_CHECK = CH.get("load_check", {})
LOAD_LINKS = (
    {ds: links[: int(LOAD_CHECK.get("links_per_dataset", 1))] for ds, links in QUALITY_LINKS.items()}
    if LOAD_CHECK.get("enabled", False)
    else {}
)
# the one timing rule of every speed comparison (commaware.channel.timing): runs of every part of every method
TIMING_RUNS = int(CH["quality"].get("timing_runs", 5))
# time against training size over the comparisons' folds (commaware.channel.speed_curve): whenever one ran
SPEED_CURVE = CH.get("speed_curve", {})
SPEED_CURVE_ON = bool(REAL) or bool(STRESS_JOBS)
# time against m (declared method vs gstools): the largest link of each real dataset, else a simulated one
SCALING = CH.get("scaling", {})
SCALING_SOURCES = (sorted(REAL) or ["sim"]) if SCALING.get("enabled", False) else []


rule channel_simulate:
    output:
        csv="results/channel/campaigns/{campaign}.csv",
        meta="results/channel/campaigns/{campaign}.yaml",
        truth="results/channel/truth/{campaign}.npz",
    wildcard_constraints:
        campaign=alt_names(SIM),
    input:
        code=code_of("channel_simulate.py"),
    params:
        spec=lambda wc: CH["simulated"][wc.campaign],
    log:
        "logs/channel/simulate_{campaign}.log",
    benchmark:
        "benchmarks/channel/simulate_{campaign}.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/channel_simulate.py"


rule channel_ingest_table:
    output:
        csv="results/channel/campaigns/{campaign}.csv",
        meta="results/channel/campaigns/{campaign}.yaml",
    wildcard_constraints:
        campaign=alt_names(TABLES),
    input:
        csv=lambda wc: CH["tables"][wc.campaign]["csv"],
        meta=lambda wc: CH["tables"][wc.campaign]["meta"],
        code=code_of("channel_ingest_table.py"),
    log:
        "logs/channel/ingest_{campaign}.log",
    benchmark:
        "benchmarks/channel/ingest_{campaign}.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/channel_ingest_table.py"


for _ds, _links in REAL.items():

    rule:
        name:
            f"channel_ingest_{_ds}"
        output:
            csv=[campaign_files(link)["csv"] for link in _links],
            meta=[campaign_files(link)["meta"] for link in _links],
        input:
            data=dataset_files(REAL_ROOT, _ds),
            code=code_of("channel_ingest_real.py"),
        params:
            dataset=_ds,
            min_samples=CH["real"]["min_samples"],
            dataset_dir=lambda w, input: os.path.commonpath(input.data),
            outputs={link: (campaign_files(link)["csv"], campaign_files(link)["meta"]) for link in _links},
        log:
            f"logs/channel/ingest_real_{_ds}.log",
        benchmark:
            f"benchmarks/channel/ingest_real_{_ds}.tsv"
        conda:
            "../envs/commaware.yaml"
        script:
            "../scripts/channel_ingest_real.py"


rule channel_fit:
    input:
        unpack(lambda wc: campaign_files(wc.campaign)),
        code=code_of("channel_fit.py"),
    output:
        fit="results/channel/fit/{campaign}.json",
        fig=report("results/channel/figures/fit_{campaign}.png", caption="../report/channel.rst", category="Ch. 2 channel", subcategory="fits"),
    wildcard_constraints:
        campaign=alt_names(SIM + TABLES),
    log:
        "logs/channel/fit_{campaign}.log",
    benchmark:
        "benchmarks/channel/fit_{campaign}.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/channel_fit.py"


rule channel_predict:
    input:
        unpack(lambda wc: campaign_files(wc.campaign)),
        fit="results/channel/fit/{campaign}.json",
        code=code_of("channel_predict.py"),
    output:
        npz="results/channel/predict/{campaign}.npz",
        fig=report("results/channel/figures/map_{campaign}.png", caption="../report/channel.rst", category="Ch. 2 channel", subcategory="maps"),
    wildcard_constraints:
        campaign=alt_names(SIM + TABLES),
    params:
        predictors=CH["predict"]["predictors"],
        sim_spec=lambda wc: CH["simulated"].get(wc.campaign),
        real_grid_cells=CH["predict"]["real_grid_cells"],
        max_samples=CH["predict"]["max_samples"],
    log:
        "logs/channel/predict_{campaign}.log",
    benchmark:
        "benchmarks/channel/predict_{campaign}.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/channel_predict.py"


# Real datasets: one fit job and one prediction job per dataset (each covers all its links), so a
# dataset of 29 links costs two interpreter start-ups instead of 58. Only the first link of each
# dataset gets figures (the report shows one per dataset; every link's parameters are tabulated).
for _ds, _links in REAL.items():

    rule:
        name:
            f"channel_fit_{_ds}"
        input:
            csv=[campaign_files(link)["csv"] for link in _links],
            meta=[campaign_files(link)["meta"] for link in _links],
            code=code_of("channel_fit_many.py"),
        output:
            fit=[f"results/channel/fit/{link}.json" for link in _links],
            fig=report(f"results/channel/figures/fit_{_links[0]}.png", caption="../report/channel.rst", category="Ch. 2 channel", subcategory="fits"),
        params:
            campaigns=_links,
            figures={_links[0]: f"results/channel/figures/fit_{_links[0]}.png"},
        log:
            f"logs/channel/fit_{_ds}.log",
        benchmark:
            f"benchmarks/channel/fit_{_ds}.tsv"
        conda:
            "../envs/commaware.yaml"
        script:
            "../scripts/channel_fit_many.py"

    rule:
        name:
            f"channel_predict_{_ds}"
        input:
            csv=[campaign_files(link)["csv"] for link in _links],
            meta=[campaign_files(link)["meta"] for link in _links],
            fit=[f"results/channel/fit/{link}.json" for link in _links],
            code=code_of("channel_predict_many.py"),
        output:
            npz=[f"results/channel/predict/{link}.npz" for link in _links],
            fig=report(f"results/channel/figures/map_{_links[0]}.png", caption="../report/channel.rst", category="Ch. 2 channel", subcategory="maps"),
        params:
            campaigns=_links,
            figures={_links[0]: f"results/channel/figures/map_{_links[0]}.png"},
            predictors=CH["predict"]["predictors"],
            real_grid_cells=CH["predict"]["real_grid_cells"],
            max_samples=CH["predict"]["max_samples"],
        log:
            f"logs/channel/predict_{_ds}.log",
        benchmark:
            f"benchmarks/channel/predict_{_ds}.tsv"
        conda:
            "../envs/commaware.yaml"
        script:
            "../scripts/channel_predict_many.py"


rule channel_quality_sim:
    input:
        unpack(lambda wc: campaign_files(wc.campaign)),
        truth="results/channel/truth/{campaign}.npz",
        fit="results/channel/fit/{campaign}.json",
        code=code_of("channel_quality_sim.py"),
    output:
        report("results/channel/quality/sim_{campaign}.csv", caption="../report/channel.rst", category="Ch. 2 channel", subcategory="tables"),
    threads: TIMING_THREADS  # timed alone (workflow/rules/common.smk)
    log:
        "logs/channel/quality_sim_{campaign}.log",
    benchmark:
        "benchmarks/channel/quality_sim_{campaign}.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/channel_quality_sim.py"


# Real datasets: one quality job per link (each timed alone: TIMING_THREADS), then one small job per
# dataset concatenating the links' rows in the sorted link order into the file the summary reads.
rule channel_quality_real_link:
    input:
        unpack(lambda wc: campaign_files(wc.link)),
        code=code_of("channel_quality_real_link.py"),
    output:
        "results/channel/quality/real/{dataset}/{link}.csv",
    wildcard_constraints:
        dataset=alt_names(sorted(QUALITY_LINKS)),
        link=alt_names(sorted(l for ls in QUALITY_LINKS.values() for l in ls)),
    params:
        index=lambda wc: REAL[wc.dataset].index(wc.link),
        quality=CH["quality"],
        load_processes=0,
    threads: TIMING_THREADS  # timed alone (workflow/rules/common.smk)
    log:
        "logs/channel/quality_real/{dataset}/{link}.log",
    benchmark:
        "benchmarks/channel/quality_real/{dataset}/{link}.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/channel_quality_real_link.py"


# The same comparison on the first links of every real dataset, beside channel.load_check.processes
# background load processes (the job takes every core, then loads them itself: a declared, reproducible
# busy machine); the same seeds, so the same folds as the quiet rows.
rule channel_quality_loaded_link:
    input:
        unpack(lambda wc: campaign_files(wc.link)),
        code=code_of("channel_quality_real_link.py"),
    output:
        "results/channel/quality/loaded/{dataset}/{link}.csv",
    wildcard_constraints:
        dataset=alt_names(sorted(LOAD_LINKS)),
        link=alt_names(sorted(l for ls in LOAD_LINKS.values() for l in ls)),
    params:
        index=lambda wc: REAL[wc.dataset].index(wc.link),
        quality=CH["quality"],
        load_processes=int(LOAD_CHECK.get("processes", 2)),
    threads: TIMING_THREADS  # timed alone, then beside its own declared load
    log:
        "logs/channel/quality_loaded/{dataset}/{link}.log",
    benchmark:
        "benchmarks/channel/quality_loaded/{dataset}/{link}.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/channel_quality_real_link.py"


rule channel_quality_loaded:
    input:
        links=[f"results/channel/quality/loaded/{ds}/{l}.csv" for ds in sorted(LOAD_LINKS) for l in LOAD_LINKS[ds]],
        code=code_of("channel_quality_concat.py"),
    output:
        "results/channel/quality/loaded.csv",
    log:
        "logs/channel/quality_loaded.log",
    benchmark:
        "benchmarks/channel/quality_loaded.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/channel_quality_concat.py"


rule channel_quality_real:
    input:
        links=lambda wc: [f"results/channel/quality/real/{wc.dataset}/{l}.csv" for l in QUALITY_LINKS[wc.dataset]],
        code=code_of("channel_quality_concat.py"),
    output:
        report("results/channel/quality/real_{dataset}.csv", caption="../report/channel.rst", category="Ch. 2 channel", subcategory="tables"),
    wildcard_constraints:
        dataset=alt_names(sorted(REAL)),
    log:
        "logs/channel/quality_real_{dataset}.log",
    benchmark:
        "benchmarks/channel/quality_real_{dataset}.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/channel_quality_concat.py"


# The stress set: the declared method against gstools on every stress campaign x seed (blocked CV
# and the held-out truth points), concatenated into results/channel/quality/stress.csv.
rule channel_quality_stress:
    input:
        code=code_of("channel_quality_stress.py"),
    output:
        "results/channel/quality/stress/{job}.csv",
    wildcard_constraints:
        job=alt_names(STRESS_JOBS),
    params:
        name=lambda wc: wc.job.rsplit("_s", 1)[0],
        seed=lambda wc: int(wc.job.rsplit("_s", 1)[1]),
        stress=STRESS,
        quality=CH["quality"],
    threads: TIMING_THREADS  # timed alone (workflow/rules/common.smk)
    log:
        "logs/channel/quality_stress/{job}.log",
    benchmark:
        "benchmarks/channel/quality_stress/{job}.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/channel_quality_stress.py"


rule channel_quality_stress_all:
    input:
        links=expand("results/channel/quality/stress/{job}.csv", job=STRESS_JOBS),
        code=code_of("channel_quality_concat.py"),
    output:
        "results/channel/quality/stress.csv",
    log:
        "logs/channel/quality_stress.log",
    benchmark:
        "benchmarks/channel/quality_stress.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/channel_quality_concat.py"


# Time against m: accuracy per m in results/, the wall times in benchmarks/.
rule channel_scaling:
    input:
        csv=lambda wc: [campaign_files(l)["csv"] for l in REAL.get(wc.source, [])],
        meta=lambda wc: [campaign_files(l)["meta"] for l in REAL.get(wc.source, [])],
        code=code_of("channel_scaling.py"),
    output:
        accuracy="results/channel/scaling/{source}.csv",
        times="benchmarks/channel/scaling_{source}.csv",
    wildcard_constraints:
        source=alt_names(SCALING_SOURCES),
    params:
        links=lambda wc: {l: (campaign_files(l)["csv"], campaign_files(l)["meta"]) for l in REAL[wc.source]}
        if wc.source in REAL
        else None,
        scaling={**SCALING, "timing_runs": TIMING_RUNS},
    threads: TIMING_THREADS  # timed alone (workflow/rules/common.smk)
    log:
        "logs/channel/scaling_{source}.log",
    benchmark:
        "benchmarks/channel/scaling_{source}.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/channel_scaling.py"


rule channel_scaling_figure:
    input:
        accuracy=expand("results/channel/scaling/{s}.csv", s=SCALING_SOURCES),
        times=expand("benchmarks/channel/scaling_{s}.csv", s=SCALING_SOURCES),
        code=code_of("channel_scaling_figure.py"),
    output:
        report("results/channel/figures/scaling.png", caption="../report/channel.rst", category="Ch. 2 channel", subcategory="figures"),
    params:
        gstools_max_m=SCALING.get("gstools_max_m", 2000),
    log:
        "logs/channel/scaling_figure.log",
    benchmark:
        "benchmarks/channel/scaling_figure.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/channel_scaling_figure.py"


# Time against training size: every fold of the real-data and stress comparisons, the
# declared method and gstools, with their paired ratio binned by training size. The figure and its table
# plot wall times: the table is a timing artifact (benchmarks/).
rule channel_speed_curve:
    input:
        real=expand("results/channel/quality/real_{d}.csv", d=sorted(QUALITY_LINKS)),
        stress=["results/channel/quality/stress.csv"] if STRESS_JOBS else [],
        code=code_of("channel_speed_curve.py"),
    output:
        fig=report("results/channel/figures/speed_curve.png", caption="../report/channel.rst", category="Ch. 2 channel", subcategory="figures"),
        table="benchmarks/channel/speed_by_size.csv",
    params:
        size_edges=SPEED_CURVE.get("size_edges", [5, 20, 50, 100, 200, 500, 1000, 2000, 5000]),
        seed=int(SPEED_CURVE.get("seed", 0)),
        n_boot=int(SPEED_CURVE.get("n_boot", 2000)),
    log:
        "logs/channel/speed_curve.log",
    benchmark:
        "benchmarks/channel/speed_curve.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/channel_speed_curve.py"


rule channel_quality_table:
    input:
        unpack(lambda wc: campaign_files(wc.campaign)),
        code=code_of("channel_quality_table.py"),
    output:
        "results/channel/quality/table_{campaign}.csv",
    wildcard_constraints:
        campaign=alt_names(TABLE_QUALITY),
    params:
        quality=CH["quality"],
    threads: TIMING_THREADS  # timed alone (workflow/rules/common.smk)
    log:
        "logs/channel/quality_table_{campaign}.log",
    benchmark:
        "benchmarks/channel/quality_table_{campaign}.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/channel_quality_table.py"


rule channel_recovery:
    input:
        code=code_of("channel_recovery.py"),
    output:
        report("results/channel/recovery.csv", caption="../report/channel.rst", category="Ch. 2 channel", subcategory="tables"),
    params:
        designs=recovery_designs(CH["recovery"]),
        seeds=CH["recovery"]["seeds"],
    log:
        "logs/channel/recovery.log",
    benchmark:
        "benchmarks/channel/recovery.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/channel_recovery.py"


rule channel_decomposition:
    input:
        code=code_of("channel_decomposition.py"),
    output:
        report("results/channel/figures/decomposition.png", caption="../report/channel.rst", category="Ch. 2 channel", subcategory="figures"),
    params:
        spec=CH["simulated"]["sim_fig38"] if "sim_fig38" in CH["simulated"] else CH["simulated"][SIM[0]],
    log:
        "logs/channel/decomposition.log",
    benchmark:
        "benchmarks/channel/decomposition.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/channel_decomposition.py"


CHANNEL_FIGURES = channel_figures(SIM, TABLES, REAL, speed_curve=SPEED_CURVE_ON)


rule channel_summary:
    input:
        fits=expand("results/channel/fit/{c}.json", c=CAMPAIGNS),
        maps=expand("results/channel/predict/{c}.npz", c=CAMPAIGNS),
        sim_quality=expand("results/channel/quality/sim_{c}.csv", c=SIM),
        real_quality=expand("results/channel/quality/real_{d}.csv", d=sorted(REAL)),
        table_quality=expand("results/channel/quality/table_{c}.csv", c=TABLE_QUALITY),
        stress_quality=["results/channel/quality/stress.csv"] if STRESS_JOBS else [],
        loaded_quality=["results/channel/quality/loaded.csv"] if LOAD_LINKS else [],
        scaling=expand("results/channel/scaling/{s}.csv", s=SCALING_SOURCES),
        scaling_times=expand("benchmarks/channel/scaling_{s}.csv", s=SCALING_SOURCES),
        scaling_fig=["results/channel/figures/scaling.png"] if SCALING_SOURCES else [],
        recovery="results/channel/recovery.csv",
        figures=[f["path"] for f in CHANNEL_FIGURES],
        code=code_of("channel_summary.py"),
    output:
        claims="results/claims/channel.json",
        section="results/report/channel.json",
        quality_fig=report("results/channel/figures/quality_real.png", caption="../report/channel.rst", category="Ch. 2 channel", subcategory="figures"),
    params:
        campaigns=CAMPAIGNS,
        sim=SIM,
        real=sorted(REAL),
        table_quality=TABLE_QUALITY,
        tables=TABLES,
        figures=CHANNEL_FIGURES,
        sim_specs=CH["simulated"],
        real_root=CH["real"]["root"],
        real_present=REAL_PRESENT,
        scaling=SCALING,
        stress_base_draws=int(STRESS.get("seeds", 1)),
        load_check=LOAD_CHECK,
        # the scale each comparison claim was decided at (its details["scale"]); null links_per_dataset: every link
        scale={
            "quality": {k: CH["quality"].get(k) for k in ("links_per_dataset", "max_cv_points", "max_link_points", "timing_runs")},
            "stress": {k: STRESS.get(k) for k in ("scale", "seeds", "min_heldout_values", "max_cv_points", "max_link_points")},
            "load_check": {k: LOAD_CHECK.get(k) for k in ("links_per_dataset", "processes")},
        },
        speed_curve=CH.get("speed_curve", {}),
    log:
        "logs/channel/summary.log",
    benchmark:
        "benchmarks/channel/summary.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/channel_summary.py"


REPORT_INPUTS["channel"] = [
    "results/claims/channel.json",
    "results/report/channel.json",
    "results/channel/figures/quality_real.png",
    *(["results/channel/figures/scaling.png"] if SCALING_SOURCES else []),
    *[f["path"] for f in CHANNEL_FIGURES],
]
