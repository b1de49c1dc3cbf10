import pytest

import walktune as wt


@pytest.fixture(scope="session")
def biped():
    return wt.Biped.default()


@pytest.fixture(scope="session")
def table2():
    from walktune.config.paths import repo_configs_dir

    return wt.Gains.from_yaml(repo_configs_dir() / "gains" / "table2.yaml")


