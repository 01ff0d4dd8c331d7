"""The reference adapter: a plant in another process, one JSON line each way per tick over TCP.

The protocol: on connect the plant sends ``{"state": [...], "state_names": [...],
"command_names": [...]}``; then every tick the adapter sends ``{"command": [...]}``
and the plant applies it, advances one control period and answers
``{"state": [...]}``; ``{"stop": true}`` ends the session. Floats travel as
JSON's shortest round-trip text, so a plant behind the socket gives the same
numbers as the same plant in-process.
"""

from __future__ import annotations

import json
import socket
from typing import Any

import numpy as np

from evoframework.errors import ConfigError
from evoframework.runtime import Medium


def _send(sock_file, obj: dict[str, Any]) -> None:
    sock_file.write((json.dumps(obj) + "\n").encode())
    sock_file.flush()


def _receive(sock_file) -> dict[str, Any]:
    line = sock_file.readline()
    if not line:
        raise ConnectionError("the plant closed the connection")
    return json.loads(line)


def parse_address(text: str) -> tuple[str, int]:
    host, _, port = str(text).rpartition(":")
    if not host or not port.isdigit() or int(port) > 65535:
        raise ConfigError("address", "must be host:port (port 0-65535)", text)
    return host, int(port)


class SocketMedium(Medium):
    """A plant in another process, over TCP, one exchange per tick."""

    def __init__(self, address: str, timeout: float = 10.0):
        host, port = parse_address(address)
        try:
            self._sock = socket.create_connection((host, port), timeout=timeout)
        except OSError as exc:
            raise ConfigError("address", f"no plant answers there ({exc.strerror or exc})", address) from None
        self._sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._file = self._sock.makefile("rwb")
        hello = _receive(self._file)
        self.state_names, self.command_names = hello["state_names"], hello["command_names"]
        self._state = np.asarray(hello["state"], dtype=float)
        self._command: list[float] = [0.0] * len(self.command_names)

    def read(self) -> np.ndarray:
        return self._state

    def write(self, command: np.ndarray) -> None:
        self._command = [float(c) for c in command]

    def advance(self) -> None:
        _send(self._file, {"command": self._command})
        self._state = np.asarray(_receive(self._file)["state"], dtype=float)

    def close(self) -> None:
        try:
            _send(self._file, {"stop": True, "command": self._command})
        except OSError:
            pass
        self._file.close()
        self._sock.close()


def serve_plant(medium: Medium, address: str, ready=None, sessions: int = 1) -> None:
    """Expose ``medium`` on ``address`` for ``sessions`` adapter connections (the reference plant).

    A stop message carrying a command applies it without advancing (a controller's
    last command, e.g. a robot's stop).
    """
    host, port = parse_address(address)
    with socket.create_server((host, port)) as server:
        if ready is not None:
            ready(server.getsockname()[1])
        for _ in range(sessions):
            conn, _ = server.accept()
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            with conn, conn.makefile("rwb") as f:
                _send(
                    f,
                    {
                        "state": medium.read().tolist(),
                        "state_names": medium.state_names,
                        "command_names": medium.command_names,
                    },
                )
                while True:
                    try:
                        msg = _receive(f)
                    except (ConnectionError, json.JSONDecodeError):
                        break
                    if "command" in msg:
                        medium.write(np.asarray(msg["command"], dtype=float))
                    if msg.get("stop"):
                        break
                    medium.advance()
                    _send(f, {"state": medium.read().tolist()})
