"""A live view: the log's channels served over the Foxglove WebSocket protocol (foxglove-sdk) while the run goes on.

``LiveView`` starts foxglove-sdk's server on its own context, advertises a channel per topic of
fggrl.log.topics (the log's JSON Schemas, JSON messages) at once, and hands a message to the server
only when a client is subscribed to its channel; otherwise it costs one check. The server queues
messages per client and drops the oldest when a client does not keep up, so a slow or vanished
client never holds the run back; what a client sends is the server's business, not the run's.
The last message of a latched topic (/tf_static: sent once per run) is sent again to each client
that subscribes to it later, or a viewer that joins mid-run would have no fixed frames.

foxglove-sdk speaks the protocol only under its new name, ``foxglove.sdk.v1``; Foxglove Studio 1.48
and Lichtblick before late 2025 offer only the old one, ``foxglove.websocket.v1``, for the same
protocol. So the SDK server listens on a loopback port of its own, and ``fggrl.view.relay`` listens
on the address the user gave, accepts either name, and passes every frame through unchanged
(docs/viewing.md, *Viewers tested*, says why a relay and what it costs).
``Mirror`` writes to the log and then to the live view; ``open_live`` is the ``--live [HOST:PORT]`` of the
commands (``fggrl run``, ``fggrl robot-study``).
"""

from __future__ import annotations

import errno
import json
import sys

from fggrl.errors import FggrlError, UsageError
from fggrl.log import topics as T
from fggrl.log.topics import SCHEMAS
from fggrl.view import LIVE_ADDRESS

BACKLOG = 1024  # messages queued per client before the oldest are dropped
LATCHED = (T.TF_STATIC,)  # topics whose last message a client that subscribes late is sent

_encode = json.JSONEncoder(separators=(",", ":"), default=lambda v: v.tolist()).encode


class LiveError(FggrlError):
    """The live view cannot start: a port in use, an address not of this machine, no foxglove-sdk (exit 2: the
    command was asked for a live view it cannot have, and does not start without it)."""


def parse_address(text: str) -> tuple[str, int]:
    """``HOST:PORT`` (or ``[IPV6]:PORT``, ``:PORT``, ``PORT``) -> (host, port); a UsageError on anything else
    (fggrl.arguments: the same rules as every command's ``--live``)."""
    import argparse

    from fggrl.arguments import split_address

    try:
        return split_address(text)
    except argparse.ArgumentTypeError as exc:
        raise UsageError(f"--live {text}: {exc} (e.g. {LIVE_ADDRESS})") from None


def open_live(address: str | None, name: str = "fggrl") -> LiveView | None:
    """The live view of a command's ``--live [HOST:PORT]``, or None without it (``fggrl run``, ``fggrl robot-study``).

    A port in use, an address not of this machine, or no foxglove-sdk raises LiveError (one line: the
    command does not start, as for any other option it cannot honour). Where to connect is said on stderr.
    """
    if address is None:
        return None
    host, port = parse_address(address)
    live = LiveView(host, port, name=name)
    print(f"live view: {live.url} (Foxglove: Open connection, Foxglove WebSocket)", file=sys.stderr)
    return live


class LiveView:
    """A Foxglove WebSocket server for one run; ``publish(topic, message, ns)``, then ``close()``."""

    def __init__(self, host: str = "127.0.0.1", port: int = 8765, name: str = "fggrl"):
        try:
            import foxglove
            import foxglove.websocket

            from fggrl.view.relay import Relay
        except ImportError:
            raise LiveError("the live view needs foxglove-sdk and websockets: pip install 'fggrl[live]'") from None
        self._foxglove = foxglove
        self._context = foxglove.Context()
        self._latched: dict[str, tuple[bytes, int]] = {}
        self._channels: dict[str, object] = {}
        try:
            self.relay = Relay(host, port)
        except OSError as e:
            problem = "the port is in use" if e.errno == errno.EADDRINUSE else (e.strerror or str(e))
            raise LiveError(f"cannot serve the live view on {host}:{port}: {problem}") from None
        try:
            self._server = foxglove.start_server(name=name, host="127.0.0.1", port=0, context=self._context,
                                                 message_backlog_size=BACKLOG, server_listener=_listener(self))
        except RuntimeError as e:
            self.relay.close()
            raise LiveError(f"cannot start the live view's server: {str(e).removeprefix('FoxgloveError: ')}") from None
        self.relay.start(f"ws://127.0.0.1:{self._server.port}")
        self.host, self.port = host, self.relay.port
        for topic in SCHEMAS:  # advertised before any client comes: a channel made later can miss its subscriber
            self._channel(topic)

    @property
    def url(self) -> str:
        from fggrl.arguments import url_host

        return f"ws://{url_host(self.host)}:{self.port}"

    def _channel(self, topic: str):
        channel = self._channels.get(topic)
        if channel is None:
            channel = self._channels[topic] = self._foxglove.Channel(
                topic, schema=SCHEMAS.get(topic, {"title": topic, "type": "object"}), context=self._context)
        return channel

    def watched(self, topic: str) -> bool:
        """Whether a client is subscribed to ``topic``."""
        return self._channel(topic).has_sinks()

    def publish(self, topic: str, message: dict, ns: int) -> None:
        channel = self._channel(topic)
        if topic in LATCHED:
            self._latched[topic] = self._bytes(topic, message), ns
        if channel.has_sinks():
            channel.log(self._latched[topic][0] if topic in LATCHED else self._bytes(topic, message), log_time=ns)

    @staticmethod
    def _bytes(topic: str, message) -> bytes:
        """``message`` as a log holds it (an absent optional field left out, never null: one JSON type per
        field, which Foxglove's schema parser needs), encoded; the scene's come encoded already."""
        return (message if isinstance(message, str) else _encode(T.as_logged(topic, message))).encode()

    def _subscribed(self, topic: str) -> None:
        """A client subscribed to ``topic``: a latched topic's last message goes out again."""
        if topic in self._latched:
            data, ns = self._latched[topic]
            self._channels[topic].log(data, log_time=ns)

    def write(self, topic: str, message: dict, log_time_ns: int) -> None:
        """The live view as a run's only writer (no log): the same as ``publish``."""
        self.publish(topic, message, log_time_ns)

    def mirror(self, log) -> Mirror:
        """A writer that writes to ``log`` and shows each message here."""
        return Mirror(log, self)

    def close(self) -> None:
        self.relay.close()
        for channel in self._channels.values():
            channel.close()
        self._server.stop()

    def __enter__(self) -> LiveView:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _listener(live: LiveView):
    """The SDK server's listener: tells the live view which topic a client subscribed to."""
    import foxglove.websocket

    class Latch(foxglove.websocket.ServerListener):
        def on_subscribe(self, client, channel) -> None:
            live._subscribed(channel.topic)

    return Latch()


class Mirror:
    """A writer that writes to ``log`` and then shows the message on ``live``."""

    def __init__(self, log, live: LiveView):
        self.log, self.live = log, live

    def write(self, topic: str, message: dict, log_time_ns: int) -> None:
        self.log.write(topic, message, log_time_ns)
        self.live.publish(topic, message, log_time_ns)
