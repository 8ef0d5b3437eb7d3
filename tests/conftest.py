"""Shared test configuration."""

import pytest


def pytest_sessionfinish(session, exitstatus):
    # An explicit selection (-k / -m) that matches nothing is not a failure;
    # a plain run that collects nothing still is (exit 5, caught in .ci/run).
    config = session.config
    if exitstatus == pytest.ExitCode.NO_TESTS_COLLECTED and (
            config.option.keyword or config.option.markexpr):
        session.exitstatus = pytest.ExitCode.OK
