"""The feedback page of the live loop: a small HTTP server on loopback only.

``GET /`` the page (decoded keyword and probabilities, attempt, remaining budget, the robot drawn
from its pose, latency of the attempt, messages such as a stalled stream, the episode summary);
``GET /state`` the state as JSON (polled by the page); ``GET /pose`` the robot's newest keypoint
positions (m) with the skeleton's names and edges;
``POST /respond`` ``{"answer": "accept" | "retry", "attempt": n}`` (the page's buttons and its
``a`` / ``r`` keys). Nothing is served on any address but loopback (refused at start).
"""

from __future__ import annotations

import json
import queue
import threading
from collections.abc import Mapping
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any

LOOPBACK = ("127.0.0.1", "localhost")


class PageState:
    """What the page shows, shared between the loop (writer) and the server (reader)."""

    def __init__(self):
        self._lock = threading.Lock()
        self._state: dict[str, Any] = {"phase": "waiting", "messages": [], "attempts": []}
        self._pose: list[list[float]] | None = None
        self._pose_index = 0
        self.skeleton: dict[str, Any] = {"names": [], "edges": []}
        self.responses: queue.Queue[tuple[str, int]] = queue.Queue()

    def update(self, **values: Any) -> None:
        with self._lock:
            self._state.update(values)

    def message(self, text: str) -> None:
        with self._lock:
            self._state["messages"] = [*self._state["messages"][-19:], text]

    def add_attempt(self, row: Mapping[str, Any]) -> None:
        with self._lock:
            self._state["attempts"] = [*self._state["attempts"], dict(row)]

    def pose(self, points: Any) -> None:
        """The robot's keypoint positions (K, 3), m, world frame."""
        rounded = [[round(float(c), 4) for c in p] for p in points]
        with self._lock:
            self._pose, self._pose_index = rounded, self._pose_index + 1

    def snapshot(self) -> dict[str, Any]:
        with self._lock:
            return json.loads(json.dumps(self._state | {"pose_index": self._pose_index},
                                         default=str))

    def latest_pose(self) -> dict[str, Any]:
        with self._lock:
            return {"index": self._pose_index, "points": self._pose, **self.skeleton}


class FeedbackPage:
    """The server thread; ``url`` once started."""

    def __init__(self, state: PageState, host: str, port: int):
        if host not in LOOPBACK:
            raise ValueError(f"the feedback page serves loopback only, not {host!r}")
        handler = type("Handler", (_Handler,), {"state": state})
        self.server = ThreadingHTTPServer(("127.0.0.1", int(port)), handler)
        self.thread = threading.Thread(target=self.server.serve_forever, name="page",
                                       daemon=True)

    @property
    def url(self) -> str:
        host, port = self.server.server_address[:2]
        return f"http://{host}:{port}/"

    def start(self) -> FeedbackPage:
        self.thread.start()
        return self

    def stop(self) -> None:
        self.server.shutdown()
        self.server.server_close()


class _Handler(BaseHTTPRequestHandler):
    state: PageState

    def log_message(self, format: str, *args: Any) -> None:  # quiet: the loop logs attempts
        return

    def _send(self, status: int, body: bytes, content_type: str) -> None:
        self.send_response(status)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        self.wfile.write(body)

    def do_GET(self) -> None:  # noqa: N802 (the stdlib's name)
        path = self.path.split("?", 1)[0]
        if path == "/":
            self._send(HTTPStatus.OK, PAGE.encode(), "text/html; charset=utf-8")
        elif path == "/state":
            self._send(HTTPStatus.OK, json.dumps(self.state.snapshot()).encode(),
                       "application/json")
        elif path == "/pose":
            self._send(HTTPStatus.OK, json.dumps(self.state.latest_pose()).encode(),
                       "application/json")
        else:
            self._send(HTTPStatus.NOT_FOUND, b"not found", "text/plain")

    def do_POST(self) -> None:  # noqa: N802
        if self.path != "/respond":
            self._send(HTTPStatus.NOT_FOUND, b"not found", "text/plain")
            return
        length = int(self.headers.get("Content-Length") or 0)
        try:
            body = json.loads(self.rfile.read(length) or b"{}")
            answer, attempt = str(body["answer"]), int(body["attempt"])
        except (ValueError, KeyError, TypeError):
            self._send(HTTPStatus.BAD_REQUEST, b"expected {answer, attempt}", "text/plain")
            return
        if answer not in ("accept", "retry"):
            self._send(HTTPStatus.BAD_REQUEST, b"answer is accept or retry", "text/plain")
            return
        self.state.responses.put((answer, attempt))
        self._send(HTTPStatus.OK, b'{"ok": true}', "application/json")


# The page itself (HTML + a polling script), shipped beside this module.
PAGE = (Path(__file__).with_name("page.html")).read_text()

