"""Golden rendered inputs, compared token by token with numbers to 1e-12 relative.

A rendered input holds floats computed with numpy and libm (sqrt, pow, exp); their last bits
differ between CPUs and builds (an AVX-512 machine's vectorised pow, another numpy), so a
byte-for-byte golden file would fail on a correct machine. The comparison splits both texts into
numbers and the text between them: the text must be identical, and each number must agree with
the golden one to 1e-12 relative (1e-300 absolute), far tighter than any physics the input
describes and far looser than the few ulps machines disagree by. ``WORKBENCH_REGEN_GOLDEN=1``
rewrites the golden files.
"""

from __future__ import annotations

import math
import os
import re
from pathlib import Path

REGEN = os.environ.get("WORKBENCH_REGEN_GOLDEN") == "1"
RTOL = 1e-12
ATOL = 1e-300
_NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?|\binf\b|\bnan\b")


_DIGEST = re.compile(r"\b[0-9a-f]{16,64}\b")


def tokens(text: str) -> list[str | float]:
    """The text as alternating literal pieces and numbers (floats). A hex digest (the scenario
    hash an input names in its header) is one opaque token: it digests floats whose last bits
    differ between machines, and the scenario it names is checked by its own tests."""
    text = _DIGEST.sub("<digest>", text)
    out: list[str | float] = []
    pos = 0
    for m in _NUMBER.finditer(text):
        out.append(text[pos:m.start()])
        out.append(float(m.group()))
        pos = m.end()
    out.append(text[pos:])
    return out


def differences(text: str, golden: str, limit: int = 5) -> list[str]:
    """Where ``text`` departs from ``golden`` (at most ``limit`` entries); empty when it
    matches."""
    a, b = tokens(text), tokens(golden)
    if len(a) != len(b):
        lines = [(k, x, y) for k, (x, y) in enumerate(zip(text.splitlines(),
                 golden.splitlines(), strict=False)) if x != y]
        where = f"first different line {lines[0][0] + 1}: {lines[0][1]!r} vs {lines[0][2]!r}" \
            if lines else "different number of lines"
        return [f"different structure ({len(a)} vs {len(b)} tokens); {where}"]
    out = []
    for x, y in zip(a, b, strict=True):
        if isinstance(x, str) or isinstance(y, str):
            if x != y:
                out.append(f"text {x!r} vs golden {y!r}")
        elif not (x == y or (math.isfinite(x) and math.isfinite(y) and abs(x - y)
                                 <= max(RTOL * max(abs(x), abs(y)), ATOL))):
            out.append(f"number {x!r} vs golden {y!r}")
        if len(out) >= limit:
            break
    return out


def check_golden(text: str, path: Path) -> None:
    """Assert ``text`` matches the golden file ``path`` (written first with REGEN)."""
    if REGEN:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    assert path.exists(), f"{path} missing: run with WORKBENCH_REGEN_GOLDEN=1"
    diff = differences(text, path.read_text())
    assert not diff, f"{path} differs (WORKBENCH_REGEN_GOLDEN=1 regenerates it): " + "; ".join(
        diff)

