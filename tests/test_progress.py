"""Progress display: a tqdm bar on a terminal, a few plain lines (no carriage returns) anywhere else."""

from __future__ import annotations

import fcntl
import io
import os
import pty
import re
import select
import struct
import termios

import pytest

from prrr.app.progress import UNSIZED, TqdmProgress

FINISHED = r"finished \((\d+)/(\d+)\) in (\d+\.\d\d) s"


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_non_terminal_writes_started_and_finished_lines_only():
    out = io.StringIO()
    bars = TqdmProgress(stream=out)
    for done in range(1, 1001):  # a thousand updates: still two lines per stage
        bars("1-DOKR", done, 1000)
    bars("1-DOKR replay", 1, 3)
    bars("1-DOKR replay", 2, 3)
    bars.close()
    bars.close()  # closing twice writes nothing more
    text = out.getvalue()
    assert "\r" not in text
    lines = text.splitlines()
    assert len(lines) == 4, lines
    assert lines[0] == "1-DOKR: started (1000 steps)"
    assert re.fullmatch(r"1-DOKR: " + FINISHED, lines[1]).groups()[:2] == ("1000", "1000")
    assert lines[2] == "1-DOKR replay: started (3 steps)"
    # A stage closed before its total (an early stop) says how far it got.
    assert re.fullmatch(r"1-DOKR replay: " + FINISHED, lines[3]).groups()[:2] == ("2", "3")


def test_unknown_total_and_disabled():
    out = io.StringIO()
    bars = TqdmProgress(stream=out)
    bars("scan", 4, 0)
    bars.close()
    lines = out.getvalue().splitlines()
    assert lines[0] == "scan: started" and re.fullmatch(r"scan: finished in \d+\.\d\d s", lines[1])
    quiet = io.StringIO()
    off = TqdmProgress(False, stream=quiet)
    off("scan", 1, 2)
    off.close()
    assert quiet.getvalue() == ""


def test_terminal_draws_a_bar_that_ends_full():
    out = _Terminal()
    bars = TqdmProgress(stream=out)
    bars("3-DOKR", 7, 300)  # a GA that stopped after 7 generations: closing completes the bar
    bars.close()
    text = out.getvalue()
    assert "\r" in text and "3-DOKR" in text and "300/300" in text and "started" not in text


def test_default_stream_is_stderr_when_the_stage_starts(capsys):
    bars = TqdmProgress()
    bars("stage", 1, 1)
    bars.close()
    err = capsys.readouterr().err
    assert err.startswith("stage: started (1 step)\n") and "\r" not in err


def test_a_note_written_during_a_stage_gets_its_own_line():
    out = _Terminal()
    bars = TqdmProgress(stream=out)
    bars("ga replay", 10, 10)
    bars.write("prrr: ga: MuJoCo replay did not settle at 3 point(s)")
    bars.close()
    lines = [line for line in out.getvalue().replace("\r", "\n").split("\n") if line.strip()]
    assert "prrr: ga: MuJoCo replay did not settle at 3 point(s)" in lines  # not glued to the bar
    plain = io.StringIO()
    bars = TqdmProgress(stream=plain)
    bars("ga replay", 10, 10)
    bars.write("a note")
    bars.close()
    assert plain.getvalue().splitlines()[:2] == ["ga replay: started (10 steps)", "a note"]
    quiet = io.StringIO()
    off = TqdmProgress(False, stream=quiet)
    off.write("a note")  # notes are not progress: written even with --quiet
    assert quiet.getvalue() == "a note\n"


def test_a_stage_ended_by_an_interrupt_says_interrupted_where_it_stopped():
    out = io.StringIO()
    with pytest.raises(KeyboardInterrupt), TqdmProgress(stream=out) as bars:
        bars("1-DOKR", 96, 141)
        raise KeyboardInterrupt
    lines = out.getvalue().splitlines()
    assert lines[0] == "1-DOKR: started (141 steps)" and len(lines) == 2
    assert re.fullmatch(r"1-DOKR: interrupted \(96/141\) after \d+\.\d\d s", lines[1]), lines
    out = io.StringIO()
    with pytest.raises(ValueError), TqdmProgress(stream=out) as bars:
        bars("1-DOKR", 3, 141)
        raise ValueError("a bad file")
    assert re.fullmatch(r"1-DOKR: stopped \(3/141\) after \d+\.\d\d s", out.getvalue().splitlines()[1])
    with TqdmProgress(stream=(out := io.StringIO())) as bars:  # no exception: a finish, early or not
        bars("1-DOKR", 7, 141)
    assert re.fullmatch(r"1-DOKR: " + FINISHED, out.getvalue().splitlines()[1])
    term = _Terminal()
    with pytest.raises(KeyboardInterrupt), TqdmProgress(stream=term) as bars:
        bars("3-DOKR", 96, 141)
        raise KeyboardInterrupt
    text = term.getvalue()
    assert "96/141" in text and "141/141" not in text and "interrupted" in text  # the bar left where it stopped


def _pty(columns: int, rows: int) -> tuple[int, int]:
    """A pseudo-terminal (master, slave) of that size (0 × 0: as ``script -qc`` gives a command)."""
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", rows, columns, 0, 0))
    return master, slave


def _drawn(master: int) -> str:
    """What the terminal got so far."""
    text = b""
    while select.select([master], [], [], 0.2)[0]:
        chunk = os.read(master, 65536)
        if not chunk:
            break
        text += chunk
    return text.decode(errors="replace")


@pytest.mark.parametrize("size", [(0, 0), (100, 30)])
def test_a_terminal_that_reports_no_size_still_gets_its_bar(size, monkeypatch):
    monkeypatch.setenv("COLUMNS", "0")  # read by shutil, not by tqdm, nor here: the terminal is asked
    monkeypatch.setenv("LINES", "0")
    master, slave = _pty(*size)
    try:
        stream = os.fdopen(slave, "w", encoding="utf-8", closefd=False)
        assert os.get_terminal_size(slave) == os.terminal_size(size)
        bars = TqdmProgress(stream=stream)
        bars("designs", 5, 42)
        bars("designs", 17, 42)
        bars.close()
        stream.flush()
        frames = [f for f in re.split(r"[\r\n]+", _drawn(master)) if f.strip()]
    finally:
        os.close(slave)
        os.close(master)
    assert frames and all("designs" in f for f in frames), frames
    assert frames[-1].lstrip().startswith("designs: 100%") and "42/42" in frames[-1], frames
    width = size[0] - 1 if size[0] else UNSIZED[0]  # tqdm keeps one column free on a sized terminal
    assert max(len(f) for f in frames) <= width, frames
