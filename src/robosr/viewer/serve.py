"""``robosr view --serve``: the report over HTTP on 127.0.0.1 only (for remote boxes via an SSH tunnel)."""

from __future__ import annotations

from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path


def make_server(path: Path, port: int) -> ThreadingHTTPServer:
    """A server that answers ``/`` (and ``/report.html``) with the file, re-read per request."""
    class Handler(BaseHTTPRequestHandler):
        def do_GET(self) -> None:
            if self.path.split("?", 1)[0] not in ("/", "/" + path.name):
                self.send_error(404, "only the report is served here")
                return
            body = path.read_bytes()
            self.send_response(200)
            self.send_header("Content-Type", "text/html; charset=utf-8")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

        def log_message(self, format: str, *args: object) -> None:  # quiet: the CLI prints the address
            return

    return ThreadingHTTPServer(("127.0.0.1", port), Handler)


def serve_file(path: Path, port: int) -> None:
    import typer

    server = make_server(path, port)
    typer.echo(f"serving {path} on http://127.0.0.1:{server.server_address[1]}/ (Ctrl-C stops)")
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.server_close()
