"""A WebSocket front that lets in only local pages and read-only requests, relaying to a
WebSocket server on a private loopback port (the Foxglove bridge's SDK server).

A browser lets any web page open a WebSocket to 127.0.0.1, and tells the server which page
in the Origin header; the foxglove-sdk server has no hook to look at it. OriginGate listens
on the public port instead and refuses the handshake (HTTP 403) unless Origin is a local
one (http(s)://localhost, 127.0.0.1 or [::1], any port) or absent (a client that is not a
browser: it is a local process, already able to read DDS). Once in, a client may only
subscribe and unsubscribe: every other request (client publish, service calls, parameter
or connection-graph requests) and every binary client message is dropped and counted, so
the bridge stays read-only whatever the server behind it would accept. There is no
authentication: anyone on this machine can read the topics served.
"""
import asyncio
import json
import re
import threading

from websockets.asyncio.client import connect
from websockets.asyncio.server import serve
from websockets.exceptions import ConnectionClosed

# Origins of pages served from this machine (scheme, loopback host, optional port).
LOCAL_ORIGIN = re.compile(r"(https?)://(localhost|127\.0\.0\.1|\[::1\])(:\d{1,5})?")
# The Foxglove WebSocket subprotocols (foxglove-sdk 0.30: the first; older clients: the
# second).
SUBPROTOCOLS = ("foxglove.sdk.v1", "foxglove.websocket.v1")
# Client requests let through: reading only.
READ_ONLY_OPS = ("subscribe", "unsubscribe")


def client_request_allowed(frame) -> bool:
    """Whether a client's frame is a read-only request (a JSON text with an op in
    READ_ONLY_OPS); binary frames (client message data, service calls) never are."""
    if not isinstance(frame, str):
        return False
    try:
        op = json.loads(frame).get("op")
    except (ValueError, AttributeError):
        return False
    return op in READ_ONLY_OPS


class OriginGate:
    """The front on host:port (port 0: any free one, see .port) before the server at
    ws://127.0.0.1:upstream_port; it runs its own asyncio loop in a daemon thread.

    counters : refused_origins (handshakes refused), dropped_requests (client frames not
    relayed), clients (sessions relayed), clients_connected (sessions open now).
    """

    def __init__(self, host: str, port: int, upstream_port: int):
        self.host, self.upstream_port = host, upstream_port
        self.counters = {"refused_origins": 0, "dropped_requests": 0, "clients": 0,
                         "clients_connected": 0}
        self._loop = asyncio.new_event_loop()
        self._stopped = None
        ready = threading.Event()
        self._failure = None
        self.port = None
        self._thread = threading.Thread(target=self._run, args=(port, ready), daemon=True)
        self._thread.start()
        ready.wait()
        if self._failure is not None:
            raise self._failure

    def _run(self, port: int, ready: threading.Event) -> None:
        asyncio.set_event_loop(self._loop)
        self._loop.run_until_complete(self._serve(port, ready))

    async def _serve(self, port: int, ready: threading.Event) -> None:
        self._stopped = asyncio.Event()
        try:
            server = await serve(self._session, self.host, port, origins=[LOCAL_ORIGIN, None],
                                 subprotocols=list(SUBPROTOCOLS),
                                 process_request=self._count_refusal, max_size=None)
        except OSError as exc:
            self._failure = exc
            ready.set()
            return
        self.port = server.sockets[0].getsockname()[1]
        ready.set()
        async with server:
            await self._stopped.wait()

    def _count_refusal(self, connection, request):
        origin = request.headers.get("Origin")
        if origin is not None and LOCAL_ORIGIN.fullmatch(origin) is None:
            self.counters["refused_origins"] += 1
        return None                     # the handshake's own origins check refuses it

    async def _session(self, client) -> None:
        self.counters["clients"] += 1
        self.counters["clients_connected"] += 1
        try:
            async with connect(f"ws://127.0.0.1:{self.upstream_port}",
                               subprotocols=[client.subprotocol or SUBPROTOCOLS[0]],
                               max_size=None) as upstream:
                await asyncio.gather(self._to_upstream(client, upstream),
                                     self._to_client(upstream, client))
        except (ConnectionClosed, OSError):
            pass
        finally:
            self.counters["clients_connected"] -= 1

    async def _to_upstream(self, client, upstream) -> None:
        try:
            async for frame in client:
                if client_request_allowed(frame):
                    await upstream.send(frame)
                else:
                    self.counters["dropped_requests"] += 1
        finally:
            await upstream.close()

    async def _to_client(self, upstream, client) -> None:
        try:
            async for frame in upstream:
                await client.send(frame)
        finally:
            await client.close()

    def stop(self) -> None:
        """Close the front and its sessions; returns when its thread has ended."""
        if self._stopped is not None and self._thread.is_alive():
            self._loop.call_soon_threadsafe(self._stopped.set)
        self._thread.join(timeout=10.0)
