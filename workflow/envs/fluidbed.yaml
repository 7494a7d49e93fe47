# The software every rule needs, for `snakemake --software-deployment-method conda` only.
# A plain `snakemake -j2` does NOT use it: it runs in the Python environment that runs
# Snakemake, where the project is installed (`pip install -e .`), and needs no network.
# Mirrors pyproject.toml's dependencies. The fluidbed package itself is not on a channel:
# under conda, put the repository on PYTHONPATH (docs/workflow.md, "Software").
channels:
  - conda-forge
dependencies:
  - python >=3.11
  - numba >=0.59
  - numpy >=1.26
  - xarray >=2024.1
  - netcdf4 >=1.6
  - scipy >=1.11
  - matplotlib-base >=3.8
  - pyyaml >=6.0
