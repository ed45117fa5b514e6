"""Shared test fixtures."""

import socket

import pytest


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
