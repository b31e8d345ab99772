"""A relay for the Foxglove WebSocket protocol under both its names, in front of foxglove-sdk's server.

The protocol is the same under ``foxglove.websocket.v1`` (Foxglove Studio up to 1.48, foxglove-bridge
0.x, Lichtblick before late 2025) and ``foxglove.sdk.v1`` (foxglove-sdk, the current app, Lichtblick
since late 2025), but foxglove-sdk's server accepts only the new name. ``Relay(host, port)`` listens
where the user asked (bound at once: a port in use raises OSError here, before the run starts);
``start(upstream)`` then accepts each client under either name, opens its own connection to the SDK
server under ``foxglove.sdk.v1`` and passes every frame through unchanged, both ways, until either side
closes. A client that reads slowly holds back only its own upstream connection, so the SDK server
drops that client's oldest messages as it does for a slow client of its own; the run never waits.
"""

from __future__ import annotations

import asyncio
import socket
import threading

from websockets.asyncio.client import connect
from websockets.asyncio.server import serve
from websockets.exceptions import ConnectionClosed

SUBPROTOCOLS = ("foxglove.sdk.v1", "foxglove.websocket.v1")  # the new name first: a client offering both gets it
UPSTREAM = "foxglove.sdk.v1"
CLOSE_TIMEOUT = 1  # seconds a closing connection waits for its peer: a client that never reads is cut after it


class Relay:
    def __init__(self, host: str, port: int):
        family = socket.AF_INET6 if ":" in host else socket.AF_INET
        self._socket = socket.socket(family, socket.SOCK_STREAM)
        try:
            self._socket.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            self._socket.bind((host, port))
            self._socket.listen(64)
        except OSError:
            self._socket.close()
            raise
        self.port = self._socket.getsockname()[1]
        self._loop = asyncio.new_event_loop()
        self._thread: threading.Thread | None = None
        self._server = None

    def start(self, upstream: str) -> None:
        """Serve clients, each relayed to ``upstream`` (the SDK server's ws:// URL)."""
        self.upstream = upstream
        ready = threading.Event()
        self._thread = threading.Thread(target=self._serve, args=(ready,), name="fggrl-live-relay", daemon=True)
        self._thread.start()
        ready.wait(10)

    def _serve(self, ready: threading.Event) -> None:
        async def main():
            self._server = await serve(self._client, sock=self._socket, subprotocols=list(SUBPROTOCOLS),
                                       compression=None, max_size=None, ping_interval=None,
                                       close_timeout=CLOSE_TIMEOUT)
            ready.set()
            await self._server.wait_closed()

        asyncio.set_event_loop(self._loop)
        self._loop.run_until_complete(main())

    async def _client(self, client) -> None:
        try:
            async with connect(self.upstream, subprotocols=[UPSTREAM], compression=None, max_size=None,
                               ping_interval=None, open_timeout=5, close_timeout=CLOSE_TIMEOUT) as server:
                pumps = [asyncio.ensure_future(_pump(client, server)), asyncio.ensure_future(_pump(server, client))]
                _, pending = await asyncio.wait(pumps, return_when=asyncio.FIRST_COMPLETED)
                for pump in pending:
                    pump.cancel()
        except Exception:  # the SDK server refused the client or went away: the client is dropped
            pass

    def close(self) -> None:
        if self._thread is None:
            self._socket.close()
            return

        self._loop.call_soon_threadsafe(self._server.close)
        self._thread.join(10)
        if not self._thread.is_alive():  # else a connection is still closing: its daemon thread ends with the process
            self._loop.close()


async def _pump(source, sink) -> None:
    """Every frame of ``source`` to ``sink``, text as text and binary as binary, until ``source`` closes."""
    try:
        async for frame in source:
            await sink.send(frame)
    except ConnectionClosed:
        pass
