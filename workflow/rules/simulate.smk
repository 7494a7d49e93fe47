# One `fluidbed run` per velocity of the sweep.
#
# The run file appears only when the run is complete (the solver renames it into place), and
# Snakemake deletes the output of a failed job, so a failure never leaves a partial
# results/runs/U*.nc; Snakemake's error message names the job's log. Checkpoints live in
# results/checkpoints/, which is not a declared output: a killed job resumes on rerun. The
# finished state stays there too (--keep-checkpoint): Snakemake deletes a finished run file it
# did not see finish (a campaign killed at that moment), and the rerun then rewrites it
# without stepping again.


rule simulate:
    input:
        config=config["base_config"],
        # editing the solver reruns the simulations (but not the analysis or plotting modules)
        solver=SIMULATION_SOURCES,
    output:
        run="results/runs/U{velocity}.nc",
    conda:
        SOFTWARE_ENV
    log:
        "results/logs/simulate/U{velocity}.log",
    benchmark:
        "results/benchmarks/simulate/U{velocity}.tsv"
    wildcard_constraints:
        velocity="|".join(v.replace(".", r"\.") for v in VELOCITIES),
    params:
        fluidbed=FLUIDBED,
        sets=set_arguments,
        checkpoint_dir=checkpoint_dir,
        solver_version=SOLVER_VERSION,
        solver_sha256=SIMULATION_SOURCES_SHA256,
    threads: config["threads"]
    shell:
        "export NUMBA_NUM_THREADS={threads}; "
        "{params.fluidbed} run {input.config:q} --out {output.run:q} {params.sets} "
        "--threads {threads} --checkpoint-dir {params.checkpoint_dir:q} --keep-checkpoint "
        "> {log:q} 2>&1 "
        "|| {{ status=$?; echo \"fluidbed run failed with exit status $status "
        "(2: invalid config or damaged checkpoint, 3: unstable run, 4: another writer, "
        "5: a write failed): see {log}\" | tee -a {log:q} >&2; "
        "exit $status; }}"
