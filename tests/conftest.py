"""Shared test fixtures."""

import socket
from collections.abc import Callable
from pathlib import Path

import pytest
from tiny_act import STATE_ONLY, make_tiny_checkpoint, tiny_zoo_yaml


@pytest.fixture(scope="module")
def offline():
    """Make any attempt to reach the network fail loudly (and tell huggingface_hub it is offline)."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("HF_HUB_OFFLINE", "1")
        connect = socket.socket.connect

        def guarded_connect(self, address):
            if self.family in (socket.AF_INET, socket.AF_INET6):
                raise AssertionError(f"network access attempted: {address}")
            return connect(self, address)

        mp.setattr(socket.socket, "connect", guarded_connect)
        yield


@pytest.fixture(scope="module")
def state_ckpt(tmp_path_factory) -> Path:
    """A tiny state-only ACT checkpoint (MetalTouch made with ``STATE_ONLY``), one per test module."""
    return make_tiny_checkpoint(tmp_path_factory.mktemp("ckpt") / "act", **STATE_ONLY)


@pytest.fixture()
def tiny_conf(tmp_path) -> Callable[..., Path]:
    """Write :func:`tiny_act.tiny_zoo_yaml` (its arguments) to ``tmp_path/tiny.yml``; return the path."""

    def write(**kwargs) -> Path:
        path = tmp_path / "tiny.yml"
        path.write_text(tiny_zoo_yaml(**kwargs))
        return path

    return write
