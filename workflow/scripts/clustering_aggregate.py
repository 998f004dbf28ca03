from commaware.clustering.pipeline import CASES, aggregate
from commaware.runlog import logged

i, o = snakemake.input, snakemake.output
with logged(snakemake.log[0]):
    aggregate(
        o.claims, o.section, o.summary, o.fig64, o.fig65, o.fig66, o.fig67,
        i.curve, i.tours, i.tour_fig, i.fig62,
        plan_jsons={c: p for c, p in zip(CASES, i.plan_json)},
        plan_npzs={c: p for c, p in zip(CASES, i.plan_npz)},
        same_jsons={c: p for c, p in zip(CASES, i.same)},
        draw_jsons={c: [p for p in i.draws if f"/{c}_" in p] for c in CASES},
        sweep_jsons=list(i.sweeps),
        **dict(snakemake.params.items()),
    )
