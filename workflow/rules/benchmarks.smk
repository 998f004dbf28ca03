"""Benchmarks that are workflow artifacts: the large-campaign benchmark of the channel stage.

channel_large_benchmark runs ``commaware.channel.large_bench.write_benchmark`` with the
``channel.large_benchmark`` config (sizes, csv_rows, exact_max_m, repeats, seed): per size m a
simulated campaign is fitted (fit_fast) and mapped on a 100 x 100 grid (exact Lemma 2 up to
local_predict.EXACT_MAX_M samples, local kriging above) in a fresh subprocess with one BLAS
thread (minimum of the repeats, peak memory), with RMSE / coverage on held-out simulated truth and
the accuracy of the local predictor against the exact one up to exact_max_m; then the ingestion
of a csv_rows-row CSV campaign.  Same table from the command line:
``python -m commaware.channel.large_bench --sizes 500 2000 20000 200000 --csv-rows 1000000 --csv out.csv``.
Off unless ``channel.large_benchmark.enabled`` (config/paper.yaml turns it on: it measures the library,
not the dissertation, and takes minutes). The job takes TIMING_THREADS (the 2 cores of the reference machine) so that no other job runs beside the timings there.
"""

LB = config["channel"]["large_benchmark"]


if LB["enabled"]:

    rule channel_large_benchmark:
        """Fit + map time, peak memory and accuracy against m, and the ingestion time of a large CSV campaign:
        benchmarks/channel/large_campaigns.csv (python -m commaware.channel.large_bench prints the same table)."""
        output:
            csv="benchmarks/channel/large_campaigns.csv",
        input:
            code=code_of("channel_large_benchmark.py"),
        params:
            sizes=LB["sizes"],
            csv_rows=LB["csv_rows"],
            exact_max_m=LB["exact_max_m"],
            repeats=LB["repeats"],
            seed=LB["seed"],
        threads: TIMING_THREADS  # timed alone (workflow/rules/common.smk)
        log:
            "logs/channel/channel_large_benchmark.log",
        benchmark:
            "benchmarks/channel/channel_large_benchmark.tsv"
        conda:
            "../envs/commaware.yaml"
        script:
            "../scripts/channel_large_benchmark.py"


    REPORT_INPUTS["channel_large_benchmark"] = ["benchmarks/channel/large_campaigns.csv"]
