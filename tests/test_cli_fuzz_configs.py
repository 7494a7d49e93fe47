"""Fuzz (issue 7): many malformed configs, each refused by `fluidbed run` with exit status 2
and one line naming the key, before any compute and without a traceback."""

import random

import pytest
import yaml

from solver import cli
from solver.config import ConfigError, default_config_dict, load_config

BAD_VALUES = ["text", None, [], {"x": 1}, True, float("nan"), float("inf"), -1.0, 0.0,
              -1e300, 1e300, 10 ** 30]


def leaf_paths(tree, prefix=()):
    for key, value in tree.items():
        if isinstance(value, dict):
            yield from leaf_paths(value, prefix + (key,))
        else:
            yield prefix + (key,), value


def mutations(seed=0, count=160):
    rng = random.Random(seed)
    defaults = default_config_dict()
    leaves = list(leaf_paths(defaults))
    cases = []
    def nested(path, value):
        config = node = {}
        for part in path[:-1]:
            node = node.setdefault(part, {})
        node[path[-1]] = value
        return config

    for path, _ in leaves:
        cases.append((nested(path, {"not": "a value"}), ".".join(path)))
    while len(cases) < count:
        path, _ = rng.choice(leaves)
        cases.append((nested(path, rng.choice(BAD_VALUES)), ".".join(path)))
    # unknown keys at every level and a missing-section shape
    cases += [({"fluid": {"colour": "blue"}}, "fluid.colour"), ({"extra": 1}, "extra"),
              ({"numerics": {"forces": {"magnus": True}}}, "numerics.forces.magnus"),
              ({"particles": 5}, "particles")]
    # a random value can be legal for its key (e.g. true for a switch): keep the invalid ones,
    # so that no case starts a simulation
    invalid = []
    for config, key in cases:
        try:
            load_config(config)
        except ConfigError:
            invalid.append((config, key))
    return invalid


def test_the_fuzz_set_is_large():
    assert len(mutations()) >= 100


@pytest.mark.parametrize("config, key", mutations())
def test_malformed_config_exits_2_with_one_line(tmp_path, capsys, config, key):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(config, allow_unicode=True))
    try:
        status = cli.main(["run", str(path), "--out", str(tmp_path / "out.nc")])
    except SystemExit as exc:  # argparse-level refusals exit the same way
        status = exc.code
    err = capsys.readouterr().err
    assert status == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("fluidbed: error:"), err
    # the key itself, or, for a limit that joins several keys (the grid size), a message
    # that names it among them
    assert key in lines[0], (key, lines[0])
    assert "Traceback" not in err
    assert not (tmp_path / "out.nc").exists()
