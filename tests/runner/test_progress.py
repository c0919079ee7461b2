"""The progress display: one line rewritten in place on a terminal, plain lines otherwise."""

from __future__ import annotations

import io

from workbench.progress import Progress


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_on_a_terminal_one_line_is_rewritten_with_done_total_and_failures():
    stream = _Tty()
    p = Progress(stream)
    assert p.tty
    p.start(3)
    p.started()
    p.started()
    p.finished("elastic_impact default lammps", "ok", failed=False)
    p.finished("elastic_impact default yade", "timeout", failed=True)
    p.close()
    text = stream.getvalue()
    assert "\n" not in text.rstrip("\n"), "no new line until the end"
    assert text.count("\r") >= 3
    assert "[2/3] runs done, 1 failed" in text
    assert "[1/3] runs done, 1 running" in text


def test_not_on_a_terminal_each_finished_run_is_one_plain_line():
    stream = io.StringIO()
    p = Progress(stream)
    assert not p.tty
    p.start(2)
    p.finished("a default lammps", "ok", failed=False, note=" (reused)")
    p.finished("a default own", "error", failed=True)
    p.close()
    assert stream.getvalue() == ("[1/2] a default lammps: ok (reused)\n"
                                 "[2/2] a default own: error (1 failed so far)\n")
    assert "\r" not in stream.getvalue()
