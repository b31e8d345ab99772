"""A small HTTP server for the Foxglove app's tests: files under a folder, with Range requests and CORS.

The app's remote-file source reads a log by HTTP Range requests from another origin, so a range is
answered with 206 and Content-Range, and Accept-Ranges, Content-Length and Content-Range are exposed
to CORS. ``RangeServer(folder, extra={"/name": path})`` serves ``folder`` (and each extra path under
its name) on 127.0.0.1 at a free port, from a thread, until ``close()``.
"""

from __future__ import annotations

import os
import re
import shutil
import threading
from email.utils import formatdate
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.parse import unquote, urlsplit

TYPES = {".html": "text/html", ".js": "text/javascript", ".json": "application/json", ".wasm": "application/wasm",
         ".css": "text/css", ".png": "image/png", ".woff2": "font/woff2", ".woff": "font/woff", ".ttf": "font/ttf"}
CORS = {"Access-Control-Allow-Origin": "*", "Access-Control-Allow-Headers": "Range",
        "Access-Control-Allow-Methods": "GET, HEAD, OPTIONS",
        "Access-Control-Expose-Headers": "Accept-Ranges, Content-Length, Content-Range"}
RANGE = re.compile(r"bytes=(\d*)-(\d*)$")


class RangeServer:
    def __init__(self, folder: Path, extra: dict[str, Path] | None = None):
        self.folder, self.extra = Path(folder).resolve(), {k: Path(v) for k, v in (extra or {}).items()}
        self.ranges = 0  # Range requests answered with 206
        server = self

        class Handler(_Handler):
            def file(self, name: str) -> Path | None:
                return server.file(name)

            def answered_range(self) -> None:
                server.ranges += 1

        self._httpd = _Server(("127.0.0.1", 0), Handler)
        self._httpd.daemon_threads = True
        self.url = f"http://127.0.0.1:{self._httpd.server_address[1]}"
        self._thread = threading.Thread(target=self._httpd.serve_forever, daemon=True)
        self._thread.start()

    def file(self, name: str) -> Path | None:
        if name in self.extra:
            return self.extra[name]
        path = (self.folder / name.lstrip("/")).resolve()
        return path if path.is_file() and path.is_relative_to(self.folder) else None

    def close(self) -> None:
        self._httpd.shutdown()
        self._httpd.server_close()


class _Server(ThreadingHTTPServer):
    def handle_error(self, request, client_address) -> None:
        import sys

        if not isinstance(sys.exc_info()[1], ConnectionError):  # a browser closed mid-request: nothing to say
            super().handle_error(request, client_address)


class _Handler(BaseHTTPRequestHandler):
    protocol_version = "HTTP/1.1"

    def file(self, name: str) -> Path | None:
        raise NotImplementedError

    def answered_range(self) -> None:
        pass

    def log_message(self, *args) -> None:
        pass

    def do_OPTIONS(self) -> None:
        self.send_response(204)
        self._headers({"Content-Length": "0"})

    def do_HEAD(self) -> None:
        self.do_GET(body=False)

    def do_GET(self, body: bool = True) -> None:
        name = unquote(urlsplit(self.path).path)
        path = self.file("/index.html" if name == "/" else name)
        if path is None:
            self.send_response(404)
            self._headers({"Content-Length": "0"})
            return
        size = path.stat().st_size
        start, end = 0, size - 1
        wanted = RANGE.match(self.headers.get("Range", "").strip())
        headers = {"Content-Type": TYPES.get(path.suffix, "application/octet-stream"), "Accept-Ranges": "bytes",
                   "Last-Modified": formatdate(path.stat().st_mtime, usegmt=True), "Cache-Control": "no-cache"}
        if wanted and wanted.group(1) + wanted.group(2):
            if wanted.group(1):
                start, end = int(wanted.group(1)), min(int(wanted.group(2) or size - 1), size - 1)
            else:  # the last N bytes
                start = max(size - int(wanted.group(2)), 0)
            if start > end:
                self.send_response(416)
                self._headers({"Content-Range": f"bytes */{size}", "Content-Length": "0"})
                return
            self.send_response(206)
            headers["Content-Range"] = f"bytes {start}-{end}/{size}"
            self.answered_range()
        else:
            self.send_response(200)
        headers["Content-Length"] = str(end - start + 1)
        self._headers(headers)
        if body:
            with open(path, "rb") as f:
                f.seek(start)
                try:
                    shutil.copyfileobj(_Limited(f, end - start + 1), self.wfile, 1 << 20)
                except (BrokenPipeError, ConnectionResetError):
                    pass  # the browser cancelled a read it no longer needs

    def _headers(self, headers: dict[str, str]) -> None:
        for key, value in {**CORS, **headers}.items():
            self.send_header(key, value)
        self.end_headers()


class _Limited:
    """The next ``n`` bytes of a file, for copyfileobj."""

    def __init__(self, f, n: int):
        self.f, self.n = f, n

    def read(self, size: int = -1) -> bytes:
        data = self.f.read(self.n if size < 0 else min(size, self.n))
        self.n -= len(data)
        return data


if __name__ == "__main__":  # python tests/foxglove_app/serve.py FOLDER: serve it, for a look by hand
    import sys

    s = RangeServer(Path(sys.argv[1] if len(sys.argv) > 1 else os.getcwd()))
    print(s.url, flush=True)
    threading.Event().wait()
