from commaware.router.pipeline import router_assumptions, write_claims_and_report
from commaware.runlog import logged

with logged(snakemake.log[0]):
    write_claims_and_report(
        snakemake.output.claims, snakemake.output.section, obstacles=snakemake.input.obstacles,
        fading=snakemake.input.fading, closed=snakemake.input.closed,
        mc=dict(zip(snakemake.params.mc_figures, snakemake.input.mc)), figures=snakemake.params.figures,
        assumptions=router_assumptions(snakemake.params.cfg),
        profile=snakemake.input.profile[0] if snakemake.input.profile else None, seed=snakemake.params.seed)
