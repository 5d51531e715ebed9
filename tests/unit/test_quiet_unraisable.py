"""Which "Exception ignored in ..." reports a stopping command hides (signals.quiet_unraisable)."""

from __future__ import annotations

import signal
import sys
import types

import pytest

from interfacelab import signals


@pytest.fixture
def hook(monkeypatch):
    """The package's hook over a recording default; RECEIVED empty at the start."""
    shown = []
    monkeypatch.setattr(sys, "unraisablehook", lambda u: shown.append(u.exc_type))
    monkeypatch.setattr(signals, "RECEIVED", [])
    signals.quiet_unraisable()
    return shown


def _report(exc_type):
    return types.SimpleNamespace(
        exc_type=exc_type, exc_value=exc_type(), exc_traceback=None, err_msg=None, object=object()
    )


def test_a_finalizer_error_is_shown_while_no_stop_came(hook):
    sys.unraisablehook(_report(ValueError))
    assert hook == [ValueError]


def test_an_interrupt_in_a_finalizer_is_not_shown(hook):
    sys.unraisablehook(_report(KeyboardInterrupt))
    assert hook == []


def test_after_a_stop_a_half_built_objects_finalizer_error_is_not_shown(hook):
    # an interrupt inside llvmlite's compilation leaves objects whose __del__ then fails
    signals.RECEIVED.append(int(signal.SIGINT))
    sys.unraisablehook(_report(AttributeError))
    sys.unraisablehook(_report(ValueError))
    assert hook == []


def test_the_hook_is_installed_once(hook):
    installed = sys.unraisablehook
    signals.quiet_unraisable()
    assert sys.unraisablehook is installed
