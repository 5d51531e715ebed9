"""Fixtures for command-line tests: run the real command in-process and check the
one-line error contract."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from interfacelab.cli.main import app


class Invoker:
    def __init__(self):
        self.runner = CliRunner()

    def __call__(self, *args: str, code: int | None = 0):
        result = self.runner.invoke(app, [str(a) for a in args])
        if code is not None:
            assert result.exit_code == code, (result.exit_code, result.stdout, result.stderr)
        return result

    def json(self, *args: str) -> dict:
        result = self(*args, "--json")
        return json.loads(result.stdout)

    def fails(self, *args: str, match: str, code: int = 2) -> str:
        """Run a command that must fail: one line on stderr, no traceback."""
        result = self(*args, code=None)
        assert result.exit_code == code, (result.exit_code, result.stdout, result.stderr)
        err = result.stderr
        assert err.count("\n") == 1 and err.endswith("\n"), repr(err)
        assert "Traceback" not in err
        assert "error:" in err
        assert match in err, (match, err)
        return err


@pytest.fixture
def cli() -> Invoker:
    return Invoker()
