# Plain `snakemake` reads this profile: two cores, as on the reference machine.
cores: 2
# A failed job's log is printed with the error (the log's path is always named).
show-failed-logs: true
