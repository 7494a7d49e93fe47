# Figures (PNG for the report, PDF for print), each registered with the report.


rule plot_fluidization:
    input:
        summary="results/summary.nc",
        verdict="results/richardson_zaki.json",
        code=PLOTTING_SOURCES,
    output:
        png=report(
            "results/plots/fluidization.png",
            caption="../report/fluidization.rst",
            category="Richardson-Zaki",
        ),
        pdf="results/plots/fluidization.pdf",
    conda:
        SOFTWARE_ENV
    log:
        "results/logs/plots/fluidization.log",
    script:
        "../scripts/plot_fluidization.py"


rule plot_axial_profiles:
    input:
        summary="results/summary.nc",
        code=PLOTTING_SOURCES,
    output:
        png=report(
            "results/plots/axial_profiles.png",
            caption="../report/axial_profiles.rst",
            category="Profiles",
        ),
        pdf="results/plots/axial_profiles.pdf",
    conda:
        SOFTWARE_ENV
    log:
        "results/logs/plots/axial_profiles.log",
    script:
        "../scripts/plot_axial_profiles.py"


rule plot_radial_profiles:
    input:
        summary="results/summary.nc",
        code=PLOTTING_SOURCES,
    output:
        png=report(
            "results/plots/radial_profiles.png",
            caption="../report/radial_profiles.rst",
            category="Profiles",
        ),
        pdf="results/plots/radial_profiles.pdf",
    conda:
        SOFTWARE_ENV
    log:
        "results/logs/plots/radial_profiles.log",
    script:
        "../scripts/plot_radial_profiles.py"


rule plot_snapshots:
    input:
        runs=run_files(SNAPSHOT_VELOCITIES or VELOCITIES),
        code=PLOTTING_SOURCES,
    output:
        png=report(
            "results/plots/snapshots.png",
            caption="../report/snapshots.rst",
            category="Snapshots",
        ),
        pdf="results/plots/snapshots.pdf",
    conda:
        SOFTWARE_ENV
    log:
        "results/logs/plots/snapshots.log",
    script:
        "../scripts/plot_snapshots.py"
