import json
import os
from collections import Counter

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")


def pytest_addoption(parser):
    parser.addoption("--fuzz-examples", type=int, default=None,
                     help="examples per fuzz test (default: a small number, part of the normal run); "
                          "the reliability campaign uses thousands (tools/campaign.py)")


def pytest_configure(config):
    # One backend for the whole session, whatever the order of the tests: the compiled
    # kernels (backend auto selects them once a run starts; select them now). The numpy
    # references run where a test asks for them (kernels.use("numpy"), tests/test_backends.py)
    # and for the whole suite with SHAREWALK_KERNELS=numpy.
    from sharewalk import kernels

    kernels.activate()
    config.addinivalue_line("markers", "slow: long tests, left out by -m 'not slow'")
    config.addinivalue_line("markers", "fuzz: the reliability campaign (tests/fuzz); sized by --fuzz-examples")


@pytest.fixture(scope="session")
def fuzz_examples(request):
    """Examples per fuzz test: ``--fuzz-examples`` or the small default of each test."""
    return request.config.getoption("--fuzz-examples")


@pytest.fixture(scope="session")
def campaign():
    """Counts of outcomes per campaign, written to ``$SHAREWALK_CAMPAIGN_OUT`` (JSON) at
    the end of the session when that variable is set (``tools/campaign.py`` reads it)."""
    counts: dict[str, Counter] = {}
    def record(name: str, outcome: str, count: int = 1) -> None:
        counts.setdefault(name, Counter())[outcome] += count
    yield record
    out = os.environ.get("SHAREWALK_CAMPAIGN_OUT")
    if out:
        with open(out, "w", encoding="utf-8") as fh:
            json.dump({k: dict(v) for k, v in counts.items()}, fh, indent=1, sort_keys=True)
