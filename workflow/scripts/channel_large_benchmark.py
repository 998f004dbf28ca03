from commaware.channel.large_bench import write_benchmark
from commaware.runlog import logged

with logged(snakemake.log[0]):
    write_benchmark(snakemake.output.csv, **snakemake.params)
