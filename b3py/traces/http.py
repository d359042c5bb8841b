"""The loopback HTTP server the viewer (``b3py view --serve``) and the debugger share: bound
to 127.0.0.1, answering only requests addressed to it by name (``Host``), with a bounded number
of threads and idle connections dropped."""

from __future__ import annotations

import http.server
import socketserver
import threading
import time
from typing import Any

#: most requests a server handles at once (each its own thread); past it a connection waits
#: in the listen queue, so a flood of connections cannot start unbounded threads
MAX_CONNECTIONS = 8
DRAIN_SECONDS = 5.0  # the longest a closing server waits for its answers in flight
#: seconds a connection may stay idle before the server drops it
CONNECTION_TIMEOUT = 10


class Handler(http.server.BaseHTTPRequestHandler):
    """A request to a loopback server: ``_local()`` refuses one not addressed to it."""

    timeout = CONNECTION_TIMEOUT  # (the socket's: a silent client is dropped)

    def log_message(self, *args: Any) -> None:  # quiet
        pass

    def _send(self, body: bytes, ctype: str, code: int = 200) -> None:
        self.send_response(code)
        self.send_header("Content-Type", ctype)
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    def _refuse(self, code: int, why: str) -> None:
        self._send(why.encode("utf-8"), "text/plain; charset=utf-8", code)

    def _names(self) -> tuple[str, str]:
        port = self.server.server_address[1]
        return f"127.0.0.1:{port}", f"localhost:{port}"

    def _local(self) -> bool:
        """Is the request addressed to this server (``Host``, and ``Origin`` when a browser
        sends one)? A web page elsewhere cannot then reach it by rebinding a name of its own
        to 127.0.0.1, nor post to it from its own origin. Refuses it (403) if not."""
        names = self._names()
        if self.headers.get("Host", "") not in names:
            self._refuse(403, f"this server answers only requests for {names[0]} or "
                         f"{names[1]}\n")
            return False
        origin = self.headers.get("Origin")
        if origin is not None and origin not in tuple(f"http://{n}" for n in names):
            self._refuse(403, f"requests from {origin} are refused\n")
            return False
        return True

    def _favicon(self) -> None:  # browsers ask; there is none
        self.send_response(204)
        self.end_headers()


def make_server(port: int, handler: type[Handler]) -> Any:
    """A threading server on 127.0.0.1:``port`` (0: a free one) that runs at most
    ``MAX_CONNECTIONS`` requests at once."""
    slots = threading.BoundedSemaphore(MAX_CONNECTIONS)

    class Server(socketserver.ThreadingMixIn, http.server.HTTPServer):
        daemon_threads = True

        def process_request(self, request: Any, client_address: Any) -> None:
            slots.acquire()  # at most MAX_CONNECTIONS threads; the rest wait their turn
            try:
                super().process_request(request, client_address)
            except BaseException:
                slots.release()
                raise

        def process_request_thread(self, request: Any, client_address: Any) -> None:
            try:
                super().process_request_thread(request, client_address)
            finally:
                slots.release()

        def drain(self, timeout: float = DRAIN_SECONDS) -> None:
            """After ``shutdown()``: wait (at most ``timeout``) for the requests in flight to be
            answered. Their threads are daemons, so a process that ends right after a command
            (``continue`` at a run's end) would otherwise cut the command's answer short."""
            end = time.monotonic() + timeout
            got = 0
            try:
                while got < MAX_CONNECTIONS:
                    left = end - time.monotonic()
                    if left <= 0 or not slots.acquire(timeout=left):
                        break
                    got += 1
            finally:
                for _ in range(got):
                    slots.release()

    return Server(("127.0.0.1", port), handler)
