"""The whole simulator: robot, rosbridge server and (optionally) the JSON API, on one loop.

`serve_forever` is what `vantage robot-sim` runs (in the foreground, until interrupted);
`BackgroundSimulator` runs the same on a thread, for tests and embedding:

    with BackgroundSimulator(SimOptions(time_scale=20), port=0) as sim:
        client = connect(sim.ws_url)
"""

from __future__ import annotations

import asyncio
import threading
from collections.abc import Callable
from dataclasses import dataclass

from vantage.core.robot.http_server import SimHttpServer
from vantage.core.robot.rosbridge_server import RosbridgeSimServer
from vantage.core.robot.safety import Secret
from vantage.core.robot.sim_robot import SimOptions, SimulatedRobot

__all__ = ["BackgroundSimulator", "SimulatorAddress", "serve_forever"]


@dataclass(frozen=True)
class SimulatorAddress:
    host: str
    port: int
    http_port: int | None

    @property
    def ws_url(self) -> str:
        return f"ws://{_url_host(self.host)}:{self.port}"

    @property
    def http_url(self) -> str | None:
        return None if self.http_port is None else f"http://{_url_host(self.host)}:{self.http_port}"


def _url_host(host: str) -> str:
    return f"[{host}]" if ":" in host else host


async def _start(
    options: SimOptions,
    host: str,
    port: int,
    http_port: int | None,
    token: Secret | None,
    log: Callable[[str], None] | None,
) -> tuple[RosbridgeSimServer, SimHttpServer | None, SimulatorAddress]:
    robot = SimulatedRobot(options)
    server = RosbridgeSimServer(robot, host=host, port=port, token=token, log=log)
    bound = await server.start()
    http = None
    if http_port is not None:
        try:
            http = SimHttpServer(
                robot, asyncio.get_running_loop(), host=host, port=http_port, token=token, log=log
            )
        except OSError:
            await server.stop()
            raise
        http.start()
    return server, http, SimulatorAddress(host, bound, None if http is None else http.port)


async def serve_forever(
    options: SimOptions,
    *,
    host: str = "127.0.0.1",
    port: int = 9090,
    http_port: int | None = None,
    token: Secret | None = None,
    log: Callable[[str], None] | None = None,
    ready: Callable[[SimulatorAddress], None] | None = None,
) -> None:
    """Run until cancelled; `ready` is called once the ports are bound."""
    server, http, address = await _start(options, host, port, http_port, token, log)
    try:
        if ready is not None:
            ready(address)
        await asyncio.Event().wait()
    finally:
        if http is not None:
            http.stop()
        await server.stop()


class BackgroundSimulator:
    """`serve_forever` on a daemon thread; `start()` returns once the ports are bound."""

    def __init__(
        self,
        options: SimOptions | None = None,
        *,
        host: str = "127.0.0.1",
        port: int = 0,
        http_port: int | None = None,
        token: Secret | None = None,
        log: Callable[[str], None] | None = None,
    ) -> None:
        self.options = options or SimOptions()
        self._args = (host, port, http_port, token, log)
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(
            target=self._loop.run_forever, name="robot-sim", daemon=True
        )
        self._server: RosbridgeSimServer | None = None
        self._http: SimHttpServer | None = None
        self.address: SimulatorAddress | None = None

    @property
    def robot(self) -> SimulatedRobot:
        assert self._server is not None, "not started"
        return self._server.robot

    @property
    def ws_url(self) -> str:
        assert self.address is not None, "not started"
        return self.address.ws_url

    @property
    def http_url(self) -> str:
        assert self.address is not None and self.address.http_url is not None
        return self.address.http_url

    def call(self, fn: Callable[[], object], timeout: float = 5.0) -> object:
        """Run `fn` on the simulator's loop (the robot is only touched there)."""

        async def run() -> object:
            return fn()

        return asyncio.run_coroutine_threadsafe(run(), self._loop).result(timeout)

    def start(self) -> BackgroundSimulator:
        self._thread.start()
        future = asyncio.run_coroutine_threadsafe(_start(self.options, *self._args), self._loop)
        try:
            self._server, self._http, self.address = future.result(10.0)
        except BaseException:
            self._loop.call_soon_threadsafe(self._loop.stop)
            self._thread.join(5.0)
            raise
        return self

    def stop(self) -> None:
        if self._server is not None:
            if self._http is not None:
                self._http.stop()
            asyncio.run_coroutine_threadsafe(self._server.stop(), self._loop).result(10.0)
            self._server = None
        if self._thread.is_alive():
            self._loop.call_soon_threadsafe(self._loop.stop)
            self._thread.join(5.0)
        if not self._thread.is_alive() and not self._loop.is_closed():
            self._loop.close()

    def __enter__(self) -> BackgroundSimulator:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()
