import pytest
import torch

torch.set_num_threads(1)

# A small network for training-speed tests; the parity test uses the default config.
SMALL_MODEL = dict(channels=16, max_lanes=64, max_agents=16, top_k=8, mlp_hidden=32)


@pytest.fixture(scope="session")
def small_cfg():
    from gohome_training.featurizer import model_config
    return model_config(SMALL_MODEL)


@pytest.fixture(scope="session")
def default_cfg():
    from gohome_training.featurizer import model_config
    return model_config({})


@pytest.fixture(scope="session")
def synthetic_scenarios():
    from gohome_training.data import load_source
    return load_source("synthetic:scenes=3,seed=0,layouts=intersection4/curve/merge")


@pytest.fixture(scope="session")
def small_dataset(synthetic_scenarios, small_cfg):
    from gohome_training.data import SampleDataset, enumerate_samples
    samples = enumerate_samples(synthetic_scenarios, small_cfg, stride=10)
    return SampleDataset(samples, small_cfg).prepare()
