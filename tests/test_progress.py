"""Progress bars show on a terminal only, unless forced: the helper and ``labwave twin`` end to end."""

import fcntl
import io
import os
import pty
import struct
import subprocess
import sys
import termios
import threading

import pytest

from labwave._progress import progress_bar

TWIN = [sys.executable, "-m", "labwave.cli", "twin", "--theory", "rayleigh", "--method", "gm", "--depth", "0.3",
        "--epsilon", "0.3", "--model", "sgn", "--ny", "3", "--losses", "none"]


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def _drawn(stream, enabled):
    bar = progress_bar(5, enabled=enabled, file=stream, desc="test")
    for _ in range(5):
        bar.update(1)
    bar.close()
    return stream.getvalue()


@pytest.mark.parametrize("enabled, on_file, on_terminal", [(None, False, True), (True, True, True),
                                                           (False, False, False)])
def test_bar_shows_on_a_terminal_unless_told(enabled, on_file, on_terminal):
    assert ("5/5" in _drawn(io.StringIO(), enabled)) is on_file
    assert ("5/5" in _drawn(_Terminal(), enabled)) is on_terminal


def test_a_closed_stream_is_no_terminal():
    stream = io.StringIO()
    stream.close()
    bar = progress_bar(3, file=stream)
    assert bar.disable
    bar.update(1)  # does nothing, raises nothing
    bar.close()


def _twin(tmp_path, *extra, stderr=subprocess.PIPE):
    out = tmp_path / "twin.nc"
    return subprocess.run([*TWIN, "--output", str(out), "--force", *extra], stdout=subprocess.PIPE,
                          stderr=stderr, cwd=tmp_path, timeout=600)


def test_twin_to_a_pipe_writes_no_bar_unless_forced(tmp_path):
    plain = _twin(tmp_path)
    assert plain.returncode == 0, plain.stderr.decode()
    assert b"\r" not in plain.stderr and b"sgn:" not in plain.stderr      # bytes: no newline translation
    assert b"steps in" in plain.stdout
    forced = _twin(tmp_path, "--progress")
    assert forced.returncode == 0, forced.stderr.decode()
    assert b"\r" in forced.stderr and b"sgn:" in forced.stderr
    assert b"\r" not in _twin(tmp_path, "--no-progress").stderr


def test_twin_on_a_terminal_shows_the_bar(tmp_path):
    """stderr on a pseudo-terminal: the default (auto) draws the bar; read as it comes, so the child never blocks."""
    main_fd, child_fd = pty.openpty()
    fcntl.ioctl(child_fd, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 80, 0, 0))  # 0 columns: tqdm draws nothing
    seen = []

    def read():
        while True:
            try:
                chunk = os.read(main_fd, 65536)
            except OSError:  # EIO: the child's end is closed, all is read
                return
            if not chunk:
                return
            seen.append(chunk)

    reader = threading.Thread(target=read, daemon=True)
    try:
        proc = subprocess.Popen([*TWIN, "--output", str(tmp_path / "twin.nc")], stdout=subprocess.DEVNULL,
                                stderr=child_fd, cwd=tmp_path)
        os.close(child_fd)
        reader.start()
        assert proc.wait(timeout=600) == 0
        reader.join(timeout=60)
    finally:
        os.close(main_fd)
    text = b"".join(seen)
    assert b"sgn:" in text and b"\r" in text
