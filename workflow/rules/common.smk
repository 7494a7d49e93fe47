# Configuration checks and helpers shared by the rules.
#
# Two layers of validation run before any job: the campaign config against
# workflow/schemas/config.schema.yaml (which also fills in defaults), then every run of the
# sweep (base config, `set` overrides, its velocity) through the solver's own validator,
# solver.config.load_config, so a value the solver would reject (a bead count that does not
# fit the pipe, a Mach number too high) stops the workflow here, naming the key.

import hashlib
import importlib.util
import json
import shlex
import sys
from pathlib import Path

from snakemake.exceptions import WorkflowError
from snakemake.utils import validate


validate(config, schema="../schemas/config.schema.yaml")


def velocity_label(velocity_cm_s):
    """Wildcard value of one velocity: cm/s with two decimals (9.45 -> '9.45', 6 -> '6.00').

    The run is made at this rounded value (0.01 cm/s), so its name and its velocity agree.
    """
    return f"{float(velocity_cm_s):.2f}"


def _check_velocity_labels():
    labels = {}
    for i, value in enumerate(config["velocities"]):
        label = velocity_label(value)
        if label in labels:
            raise WorkflowError(
                f"config: velocities[{i}] = {value}: same run name U{label} as "
                f"velocities[{labels[label]}]; velocities are named to 0.01 cm/s"
            )
        labels[label] = i
    if "inlet.superficial_velocity" in config["set"]:
        raise WorkflowError(
            "config: set.inlet.superficial_velocity: is set per run from `velocities`; "
            "remove it from `set`"
        )
    for i, value in enumerate(config["fit"]["exclude_velocities"]):
        if velocity_label(value) not in labels:
            raise WorkflowError(
                f"config: fit.exclude_velocities[{i}] = {value}: not one of the swept velocities"
            )
    return sorted(labels, key=float)


#: the swept velocities, as wildcard labels, in increasing order
VELOCITIES = _check_velocity_labels()
SNAPSHOT_VELOCITIES = [
    label
    for label in (velocity_label(v) for v in config["plots"]["snapshot_velocities"])
    if label in VELOCITIES
]


# --------------------------------------------------------------------------------------
# The solver package: its sources are inputs, so that editing the solver reruns what it made.
def _solver_sources():
    spec = importlib.util.find_spec("solver")
    if spec is None or not spec.submodule_search_locations:
        raise WorkflowError(
            "the fluidbed package (`import solver`) is not installed in the Python running "
            f"Snakemake ({sys.executable}); run `pip install -e .` first"
        )
    package = Path(list(spec.submodule_search_locations)[0])
    return sorted(str(p) for p in package.glob("*.py"))


_ALL_SOURCES = _solver_sources()
#: modules read by the analysis and the figures only; editing them must not rerun simulations
# (correlations.py reaches a run only through config's advisory warnings, never its results;
# reference.py serves `fluidbed compare` only)
_ANALYSIS = {"analysis.py", "correlations.py"}
_POST_PROCESSING = _ANALYSIS | {"plotting.py", "reference.py"}
SIMULATION_SOURCES = [p for p in _ALL_SOURCES if Path(p).name not in _POST_PROCESSING]
ANALYSIS_SOURCES = [p for p in _ALL_SOURCES if Path(p).name in _ANALYSIS]
PLOTTING_SOURCES = [p for p in _ALL_SOURCES if Path(p).name in _ANALYSIS | {"plotting.py"}]


def _sources_digest(paths):
    digest = hashlib.sha256()
    for path in paths:
        digest.update(Path(path).name.encode())
        digest.update(Path(path).read_bytes())
    return digest.hexdigest()


SIMULATION_SOURCES_SHA256 = _sources_digest(SIMULATION_SOURCES)

import solver as _solver_package  # light: only its version string

SOLVER_VERSION = _solver_package.__version__


def _solver_command():
    """The solver command as shell text: each word quoted, so a path with spaces or shell
    characters reaches the shell as one inert word. A string is split as a shell would split
    it (quote a path that holds spaces); a list gives the words themselves."""
    given = config["fluidbed"]
    if given:
        try:
            words = shlex.split(given) if isinstance(given, str) else [str(w) for w in given]
        except ValueError as exc:
            raise WorkflowError(f"config: fluidbed = {given!r}: not a valid command ({exc})")
        if not words:
            raise WorkflowError(f"config: fluidbed = {given!r}: names no command")
        return shlex.join(words)
    beside = Path(sys.executable).parent / "fluidbed"
    if beside.exists():
        return shlex.quote(str(beside))
    return f"{shlex.quote(sys.executable)} -m solver"


FLUIDBED = _solver_command()


# --------------------------------------------------------------------------------------
# One run of the sweep: the base config, the campaign's `set`, its velocity.
def _yaml_text(value):
    """A value as the YAML text `--set` parses (JSON is YAML)."""
    return json.dumps(value)


def run_overrides(label):
    """The `--set` strings of the run U{label}: the campaign's `set`, then its velocity."""
    items = [f"{key}={_yaml_text(value)}" for key, value in config["set"].items()]
    velocity_m_s = round(float(label) / 100.0, 10)
    items.append(f"inlet.superficial_velocity={velocity_m_s!r}")
    return items


def _resolved_run_configs():
    from solver.config import ConfigError, load_config

    resolved = {}
    for label in VELOCITIES:
        try:
            cfg = load_config(config["base_config"], overrides=run_overrides(label))
        except ConfigError as exc:
            raise WorkflowError(
                f"config: run U{label} (base_config {config['base_config']}, its `set` "
                f"overrides and velocity {label} cm/s) is invalid: {exc}"
            ) from None
        resolved[label] = cfg.to_dict()
    return resolved


#: the validated run config of each velocity, as nested dicts (SI)
RUN_CONFIGS = _resolved_run_configs()


def set_arguments(wildcards):
    """The `--set` arguments of one run, quoted for the shell."""
    return " ".join(f"--set {shlex.quote(item)}" for item in run_overrides(wildcards.velocity))


def checkpoint_dir(wildcards):
    """Where the run keeps its checkpoints, outside the declared outputs (a killed job resumes).

    Keyed by the resolved run config and the solver's sources, so a changed parameter or solver
    never resumes from a stale checkpoint.
    """
    text = json.dumps([RUN_CONFIGS[wildcards.velocity], SIMULATION_SOURCES_SHA256], sort_keys=True)
    key = hashlib.sha256(text.encode()).hexdigest()[:12]
    return f"results/checkpoints/U{wildcards.velocity}/{key}"


def run_files(velocities=None):
    return expand("results/runs/U{velocity}.nc", velocity=velocities or VELOCITIES)


#: the software of every rule, for `--software-deployment-method conda` only; a plain run
#: uses the Python environment running Snakemake (no conda, no network at run time)
SOFTWARE_ENV = "../envs/fluidbed.yaml"
