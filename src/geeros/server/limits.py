"""What any client may cost the server: command budgets, HTTP timeouts, connections per address.

* :class:`RateLimit`: a token bucket per connection; a message beyond the budget is
  dropped before it is parsed; a connection with over :data:`FLOOD_DROPS_PER_S` drops in
  a second is not read until its bucket has refilled, so a flooding client is slowed
  down by TCP flow control instead of costing the server CPU (docs/protocol.md gives the
  figures).
* :class:`GuardedSite`: aiohttp's TCP site whose connections pass through
  :class:`_GuardedProtocol`: at most :data:`MAX_CONNECTIONS_PER_ADDRESS` open connections
  per client address (beyond, an HTTP 503 with a message, then close), and the request's
  headers must arrive within :data:`HEADER_TIMEOUT_S` (else an HTTP 408, then close), so
  half-open or trickling sockets cannot pile up. Idle keep-alive connections are closed
  by aiohttp itself after :data:`KEEPALIVE_TIMEOUT_S`.
"""

from __future__ import annotations

import asyncio
import collections
import time
from typing import Any

from aiohttp import web

from geeros.i18n import _t

#: Command budget of a ``/ws`` connection: messages per second, sustained, and burst.
#: MyViz sends 10 per second (one per widget timer), the maker's API less.
ROBOT_RATE_PER_S = 50.0
ROBOT_BURST = 100
#: Command budget of a ``/twin`` connection: the cockpit sends at most 50 drive messages
#: per second (one per 20 ms while the joystick moves) plus its sliders.
TWIN_RATE_PER_S = 100.0
TWIN_BURST = 200
#: A connection with more messages than this dropped within one second is flooding (a
#: client sending 1,000 a second is still read at once): it is not read until its
#: bucket has refilled.
FLOOD_DROPS_PER_S = 2000
#: Open connections one client address may hold (1,000 ``/ws`` clients from one machine
#: still fit).
MAX_CONNECTIONS_PER_ADDRESS = 1100
#: Seconds a new connection has to send its complete HTTP request headers.
HEADER_TIMEOUT_S = 10.0
#: Seconds an idle HTTP keep-alive connection stays open (aiohttp's ``keepalive_timeout``).
KEEPALIVE_TIMEOUT_S = 15.0
#: Seconds between WebSocket pings; a peer that does not answer within half of it is
#: closed (aiohttp's ``heartbeat``).
HEARTBEAT_S = 30.0


class RateLimit:
    """A token bucket: :meth:`allow` is true for at most ``burst`` calls at once and
    ``rate`` calls per second in the long run.

    >>> bucket = RateLimit(rate=10.0, burst=2, clock=lambda: 0.0)
    >>> [bucket.allow() for _ in range(3)]
    [True, True, False]
    """

    def __init__(self, rate: float, burst: int, clock: Any = time.monotonic) -> None:
        self.rate = float(rate)
        self.burst = float(burst)
        self._clock = clock
        self._tokens = float(burst)
        self._last = clock()
        self.dropped = 0
        self._window_start = self._last
        self._window_drops = 0

    def allow(self) -> bool:
        """Take a token if there is one; count a drop otherwise."""
        now = self._clock()
        self._tokens = min(self.burst, self._tokens + (now - self._last) * self.rate)
        self._last = now
        if self._tokens >= 1.0:
            self._tokens -= 1.0
            return True
        self.dropped += 1
        if now - self._window_start >= 1.0:
            self._window_start, self._window_drops = now, 0
        self._window_drops += 1
        return False

    @property
    def refill_s(self) -> float:
        """Seconds the empty bucket takes to refill (``burst / rate``)."""
        return self.burst / self.rate

    @property
    def flooding(self) -> bool:
        """Whether over :data:`FLOOD_DROPS_PER_S` messages were dropped this second."""
        return self._window_drops > FLOOD_DROPS_PER_S

    async def pause(self) -> None:
        """After a drop: if the connection is :attr:`flooding`, wait until the bucket is
        full again (:attr:`refill_s`) and read nothing meanwhile, so that the client waits
        on TCP flow control instead of costing CPU; else let the other connections run."""
        if self.flooding:
            self._window_drops = 0
            await asyncio.sleep(self.refill_s)
        else:
            await asyncio.sleep(0)


class ConnectionCounter:
    """Open connections per client address."""

    def __init__(self, limit: int = MAX_CONNECTIONS_PER_ADDRESS) -> None:
        self.limit = limit
        self.open: collections.Counter[str] = collections.Counter()
        self.refused = 0
        self.timed_out = 0

    def acquire(self, address: str) -> bool:
        if self.open[address] >= self.limit:
            self.refused += 1
            return False
        self.open[address] += 1
        return True

    def release(self, address: str) -> None:
        self.open[address] -= 1
        if self.open[address] <= 0:
            del self.open[address]


def _http_response(status: str, text: str) -> bytes:
    body = (text + "\n").encode("utf-8")
    head = (f"HTTP/1.1 {status}\r\nContent-Type: text/plain; charset=utf-8\r\n"
            f"Content-Length: {len(body)}\r\nConnection: close\r\n\r\n")  # fmt: skip
    return head.encode("ascii") + body


class _GuardedProtocol(asyncio.Protocol):
    """aiohttp's request handler behind the per-address cap and the header timeout."""

    def __init__(self, inner: Any, counter: ConnectionCounter, header_timeout_s: float) -> None:
        self.inner = inner
        self.counter = counter
        self.header_timeout_s = header_timeout_s
        self.address: str | None = None
        self.transport: asyncio.Transport | None = None
        self._timer: asyncio.TimerHandle | None = None
        self._tail = b""
        self._head_bytes = 0

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        assert isinstance(transport, asyncio.Transport)
        self.transport = transport
        peer = transport.get_extra_info("peername")
        address = str(peer[0]) if isinstance(peer, tuple) and peer else "?"
        if not self.counter.acquire(address):
            limit = self.counter.limit
            transport.write(_http_response("503 Service Unavailable", _t(
                "too many connections from {address} (at most {limit}); close some and retry",
                address=address,
                limit=limit
            )))  # fmt: skip
            transport.close()
            return
        self.address = address
        self.inner.connection_made(transport)
        self._timer = asyncio.get_running_loop().call_later(
            self.header_timeout_s, self._header_timeout
        )

    def _header_timeout(self) -> None:
        self._timer = None
        self.counter.timed_out += 1
        if self.transport is not None and not self.transport.is_closing():
            self.transport.write(_http_response("408 Request Timeout", _t(
                "the request headers did not arrive within {header_timeout_s:g} s",
                header_timeout_s=self.header_timeout_s
            )))  # fmt: skip
            self.transport.close()

    def data_received(self, data: bytes) -> None:
        if self.address is None:
            return  # refused: ignore what it sends until the close
        if self._timer is not None:
            # The headers end at the first blank line; 64 KiB without one is refused by
            # aiohttp's own header limits before that.
            self._head_bytes += len(data)
            if b"\r\n\r\n" in self._tail + data[:65536] or self._head_bytes > 65536:
                self._timer.cancel()
                self._timer = None
            else:
                self._tail = data[-3:]
        self.inner.data_received(data)

    def eof_received(self) -> bool | None:
        if self.address is None:
            return None
        return self.inner.eof_received()

    def pause_writing(self) -> None:
        if self.address is not None:
            self.inner.pause_writing()

    def resume_writing(self) -> None:
        if self.address is not None:
            self.inner.resume_writing()

    def connection_lost(self, exc: Exception | None) -> None:
        if self._timer is not None:
            self._timer.cancel()
            self._timer = None
        if self.address is None:
            return
        self.counter.release(self.address)
        self.address = None
        self.inner.connection_lost(exc)


class GuardedSite(web.TCPSite):
    """A :class:`aiohttp.web.TCPSite` whose connections go through the guard."""

    def __init__(
        self,
        runner: web.BaseRunner,
        host: str,
        port: int,
        counter: ConnectionCounter,
        header_timeout_s: float = HEADER_TIMEOUT_S,
    ) -> None:
        super().__init__(runner, host, port)
        self.counter = counter
        self.header_timeout_s = header_timeout_s

    async def start(self) -> None:
        self._runner._reg_site(self)
        server = self._runner.server
        if server is None:
            raise RuntimeError("the runner is not set up")
        counter, timeout = self.counter, self.header_timeout_s
        self._server = await asyncio.get_running_loop().create_server(
            lambda: _GuardedProtocol(server(), counter, timeout),
            self._host, self._port, backlog=self._backlog,
        )  # fmt: skip
        self._bound_port = self._server.sockets[0].getsockname()[1]
