import pytest

from tcenv.config.scenario import Scenario


@pytest.fixture(scope="session")
def flat60():
    return Scenario(name="flat-60", target_speed_kmh=60.0)
