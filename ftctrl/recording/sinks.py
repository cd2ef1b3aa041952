"""Where a recording goes (``--rerun MODE``): a file, a local viewer, a viewer over gRPC, or a
web viewer served from here; and :class:`Sink`, what a run's and a sweep's recorder share.

Modes:

- ``off``: nothing;
- ``save:PATH.rrd``: write a recording file;
- ``spawn``: start a local viewer and stream to it live; when no viewer can start here (no
  display, no ``rerun`` executable, or the viewer does not bind its port), say so in one line and
  save to ``<out>/<fallback>`` instead, losing nothing;
- ``connect:URL``: stream live to a running viewer over gRPC (``rerun+http://host:port/proxy``);
- ``serve[:HOST[:PORT]]``: start rerun's gRPC server and web viewer bound to HOST (default
  127.0.0.1; the web viewer on PORT, default 9090, or the port rerun moved to when that one was
  taken), print the address rerun bound, and keep serving after the command, terminal or not,
  until Ctrl-C or SIGTERM. It stops cleanly: the stream is flushed and disconnected before the
  server goes.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path


class RerunUnavailable(RuntimeError):
    pass


def parse_mode(mode: str) -> tuple[str, str | None]:
    """``"save:run.rrd"`` -> ("save", "run.rrd"); ``"save"`` -> ("save", None) (the caller picks
    the path in the output directory); ``"serve:0.0.0.0:8080"`` -> ("serve", "0.0.0.0:8080");
    validates the mode (ValueError if bad)."""
    if mode in ("off", "spawn", "serve", "save"):
        return mode, None
    for kind in ("save", "connect"):
        if mode.startswith(kind + ":") and len(mode) > len(kind) + 1:
            return kind, mode[len(kind) + 1 :]
    if mode.startswith("serve:") and len(mode) > len("serve:"):
        serve_address(mode[len("serve:") :])  # raises ValueError when bad
        return "serve", mode[len("serve:") :]
    raise ValueError("off, save, save:PATH.rrd, spawn, connect:URL, serve or serve:HOST[:PORT]")


def serve_address(text: str | None) -> tuple[str, int]:
    """``"HOST[:PORT]"`` of ``--rerun serve:...`` -> (host, web viewer port); default 127.0.0.1:9090."""
    if not text:
        return "127.0.0.1", 9090
    host, _, port = text.rpartition(":") if text.count(":") == 1 else (text, "", "")
    if not host or (port and not (port.isdigit() and 0 < int(port) < 65536)):
        raise ValueError("off, save, save:PATH.rrd, spawn, connect:URL, serve or serve:HOST[:PORT] (PORT 1-65535)")
    return host, int(port) if port else 9090


def viewer_can_start() -> tuple[bool, str]:
    """Whether ``rr.spawn`` can work here: a viewer executable and a display are needed."""
    if viewer_binary() is None:
        return False, "no 'rerun' viewer executable"
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        return False, "no display (DISPLAY / WAYLAND_DISPLAY unset)"
    return True, ""


def viewer_binary() -> str | None:
    """The rerun viewer binary itself (the one rerun-sdk ships, not its Python wrapper, so that
    stopping it stops the viewer), else a ``rerun`` on PATH or beside the interpreter."""
    import importlib.util

    spec = importlib.util.find_spec("rerun_cli")
    if spec is not None and spec.origin:
        exe = Path(spec.origin).parent / ("rerun.exe" if sys.platform.startswith("win") else "rerun")
        if exe.exists():
            return str(exe)
    beside = Path(sys.executable).parent / "rerun"
    return shutil.which("rerun") or (str(beside) if beside.exists() else None)


def _port_bound(port: int, timeout: float, host: str = "127.0.0.1") -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        with socket.socket() as s:
            s.settimeout(0.2)
            if s.connect_ex((host, port)) == 0:
                return True
        time.sleep(0.1)
    return False


def _free_port(host: str, wanted: int = 0) -> int:
    """``wanted`` if it can be bound on ``host`` now, else a free port the OS picks."""
    for port in (wanted, 0) if wanted else (0,):
        with socket.socket() as s:
            try:
                s.bind((host, port))
            except OSError:
                continue
            return s.getsockname()[1]
    raise OSError(f"no free port on {host}")


def _host_port(url: str) -> tuple[str, int]:
    """``rerun+http://127.0.0.1:9876/proxy`` -> ("127.0.0.1", 9876)."""
    from urllib.parse import urlparse

    u = urlparse(url.replace("rerun+", "", 1))
    return (u.hostname or "127.0.0.1"), (u.port or 9876)


class WebServer:
    """rerun's gRPC server and web viewer in a child process (``rerun --serve-web``), bound to
    ``host``: the SDK's own servers listen on every interface. :attr:`web_port` is the port the
    child reports it bound (rerun moves the web viewer when the asked one is taken)."""

    def __init__(self, host: str, web_port: int, timeout: float = 15.0):
        exe = viewer_binary()
        if exe is None:
            raise RerunUnavailable("no 'rerun' executable")
        self.host = host
        self.grpc_port = _free_port(host)
        self.asked = web_port
        web_port = _free_port(host, web_port)  # the asked port if free, else one the OS picks (rerun would give up)
        cmd = [exe, "--serve-web", "--bind", host, "--port", str(self.grpc_port), "--web-viewer-port", str(web_port)]
        self.lines: list[str] = []
        # a session of its own: Ctrl-C in the terminal reaches ftctrl, which stops the server
        self.proc = subprocess.Popen(
            cmd,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            errors="replace",
            start_new_session=True,
        )
        self._found = threading.Event()
        self.web_port: int | None = None
        threading.Thread(target=self._read, daemon=True).start()
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and self.proc.poll() is None and not self._found.is_set():
            self._found.wait(0.1)
            if (
                self.web_port is None
                and time.monotonic() > deadline - timeout / 2
                and _port_bound(web_port, 0.1, self._connect_host)
            ):
                self.web_port = web_port  # no "Hosting a web-viewer at" line (another rerun version): the asked port
        up = self.proc.poll() is None and _port_bound(self.grpc_port, max(0.5, deadline - time.monotonic()), self._connect_host)
        if self.web_port is None or not up:
            tail = "; ".join(line for line in self.lines[-3:] if line.strip())
            self.stop()
            raise RerunUnavailable(f"'rerun --serve-web' did not start ({tail or 'no output'})")

    def _read(self) -> None:
        pattern = re.compile(r"Hosting a web-viewer at https?://[^\s:/]+:(\d+)")
        for line in self.proc.stdout:
            line = re.sub(r"\x1b\[[0-9;]*m", "", line.rstrip())
            self.lines.append(line)
            del self.lines[:-50]
            m = pattern.search(line)
            if m and self.web_port is None:
                self.web_port = int(m.group(1))
                self._found.set()

    @property
    def grpc_url(self) -> str:
        return f"rerun+http://{self._connect_host}:{self.grpc_port}/proxy"

    @property
    def _connect_host(self) -> str:
        return "127.0.0.1" if self.host in ("0.0.0.0", "::", "") else self.host

    @property
    def viewer_url(self) -> str:
        from urllib.parse import quote

        shown = socket.gethostname() if self.host in ("0.0.0.0", "::", "") else self.host
        return f"http://{shown}:{self.web_port}/?url={quote(f'rerun+http://{shown}:{self.grpc_port}/proxy', safe='')}"

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(5.0)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5.0)


def open_sink(rec, kind: str, target, out_dir, bp, announce, fallback: str = "recording.rrd"):
    """Attach ``rec`` to its sink; ``spawn``, ``connect`` and ``serve`` fall back to saving
    ``<out_dir>/<fallback>`` when no viewer can be reached. ``bp`` (the first blueprint of a live
    sink) may be None. Returns (kind, target, path, server)."""
    path = server = None
    if kind == "spawn":
        ok, why = viewer_can_start()
        if ok:
            _spawn(rec, bp)
            ok = _port_bound(9876, 5.0)
            why = why or "the viewer did not bind port 9876"
        if not ok:
            kind, target = "save", str(Path(out_dir) / fallback)
            announce(f"rerun: cannot start a viewer here ({why}); saving to {target} instead")
    elif kind == "connect":
        host, port = _host_port(target)
        if _port_bound(port, 2.0, host):
            rec.connect_grpc(target, default_blueprint=bp)
        else:
            old, kind, target = target, "save", str(Path(out_dir) / fallback)
            announce(f"rerun: no viewer listening at {old}; saving to {target} instead")
    elif kind == "serve":
        host, web_port = serve_address(target)
        try:
            server = WebServer(host, web_port)
        except (RerunUnavailable, OSError) as err:
            kind, target = "save", str(Path(out_dir) / fallback)
            announce(f"rerun: cannot serve here ({err}); saving to {target} instead")
        else:
            rec.connect_grpc(server.grpc_url, default_blueprint=bp)
            moved = "" if server.web_port == web_port else f" (port {web_port} was taken)"
            announce(f"rerun: serving on {host}; open {server.viewer_url}{moved}")
    if kind == "save":
        target = target or str(Path(out_dir) / fallback)
        path = Path(target)
        path.parent.mkdir(parents=True, exist_ok=True)
        rec.save(path)  # the blueprint is sent at the end, built from what was logged
    return kind, target, path, server


def _spawn(rec, bp) -> None:
    """``rec.spawn``, which looks for ``rerun`` on PATH only: with the viewer binary of rerun-sdk
    on PATH for the call when it is not there."""
    exe = viewer_binary()
    old = os.environ.get("PATH", "")
    if exe and shutil.which("rerun") is None:
        os.environ["PATH"] = str(Path(exe).parent) + os.pathsep + old
    try:
        rec.spawn(default_blueprint=bp)
    finally:
        os.environ["PATH"] = old


def close_sink(rec, kind: str) -> None:
    """``save``: close the file (which flushes it); else flush ``rec``. A ``serve`` sink keeps
    serving (:func:`serve_until_interrupted`)."""
    if kind == "save":
        rec.disconnect()
    else:
        rec.flush()


def serve_until_interrupted(server: WebServer | None, announce, rec=None) -> None:
    """Keep ``server`` serving until Ctrl-C or SIGTERM (terminal or not), then stop it: ``rec``
    (the stream connected to it) flushed and disconnected first, so that no write is cut off
    (rerun logs an ERROR for a connection severed under it)."""
    if server is None:
        return
    announce(f"rerun: still serving {server.viewer_url}; Ctrl-C (or SIGTERM) stops it")

    def on_term(signum, frame):
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGTERM, on_term) if threading.current_thread() is threading.main_thread() else None
    try:
        while server.proc.poll() is None:
            time.sleep(0.2)
        announce("rerun: the web viewer server stopped")
    except KeyboardInterrupt:
        pass
    finally:
        if rec is not None:
            try:
                rec.flush()
                rec.disconnect()
            except Exception:  # stopping must not fail: the server goes anyway
                pass
        server.stop()
        if old is not None:
            signal.signal(signal.SIGTERM, old)



class Sink:
    """The sink of one recording and its end, shared by :class:`ftctrl.recording.Recorder` and
    :class:`ftctrl.recording.SweepRecorder`: :meth:`_open` attaches :attr:`rec`, :meth:`close`
    ends it after the last data, :meth:`abort` after an error, :meth:`wait` keeps a ``serve``
    sink serving (and says where a file went)."""

    def _mode(self, mode: str, announce) -> None:
        self.kind, self.target = parse_mode(mode)
        self.enabled = self.kind != "off"
        self.announce = announce or (lambda msg: print(msg, file=sys.stderr))
        self.path: Path | None = None
        self.rel: str | None = None  # the path inside the command's output directory (set by session())
        self.server: WebServer | None = None
        self.live = False
        self._closed = False

    def _open(self, recording_id: str, out_dir, fallback: str, blueprint=None) -> None:
        """Attach :attr:`rec` to its sink. ``blueprint``: a callable giving the first blueprint
        of a live sink (a file gets its blueprint at the end, built from what was logged)."""
        import rerun as rr  # here, not at import: a command that records nothing never loads rerun

        self.rec = rr.RecordingStream("ftctrl", recording_id=recording_id)
        self.live = self.kind in ("spawn", "connect", "serve")
        bp = blueprint() if (self.live and blueprint is not None) else None
        self.kind, self.target, self.path, self.server = open_sink(
            self.rec, self.kind, self.target, out_dir, bp, self.announce, fallback=fallback
        )
        self.live = self.kind != "save"

    @property
    def url(self) -> str | None:
        return self.server.viewer_url if self.server is not None else None

    def close(self) -> None:
        """Close a saved file (flushing it) or flush a live stream; a ``serve`` sink keeps serving."""
        if self.enabled and not self._closed:
            self._closed = True
            close_sink(self.rec, self.kind)

    def abort(self) -> None:
        """After an error: what was logged is flushed (a file stays readable) and a server stops."""
        if not self.enabled:
            return
        try:
            self.close()
        finally:
            if self.server is not None:
                self.server.stop()
                self.server = None

    def wait(self) -> None:
        """Say where a saved file went; ``serve``: keep serving until Ctrl-C or SIGTERM, then stop."""
        if not self.enabled:
            return
        if self.path is not None:
            print(f"wrote rerun recording {self.path}")
        sys.stdout.flush()
        serve_until_interrupted(self.server, self.announce, self.rec)
