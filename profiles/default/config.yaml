# Plain `snakemake` reads this profile: two cores, as on the reference machine.
cores: 2
