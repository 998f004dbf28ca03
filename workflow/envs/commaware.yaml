# Conda environment for `snakemake --sdm conda`: the same pinned set as environment.lock.
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - -r ../../environment.lock
      - -e ../..
