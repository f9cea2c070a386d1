"""Hostile scenario files fail fast through the CLI: exit 2 and a message naming the
problem, never a hang or a traceback. ``benchmarks/bench_hostile_yaml.py`` times the same
documents (:data:`HOSTILE`)."""

from __future__ import annotations

import contextlib
import signal
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from sim.cli import main
from sim.core.errors import ExitCode
from sim.scenario import MAX_AGENTS, MAX_BYTES, MAX_DEPTH, MAX_NODES

HANG = 20.0  # seconds: far beyond any answer, short enough to fail instead of hanging
DATA = Path(__file__).resolve().parents[2] / "data"


def _hexagon(old: str = "", new: str = "") -> bytes:
    text = (DATA / "hexagon.yaml").read_text()
    assert old in text
    return text.replace(old, new, 1).encode()


def _laughs() -> bytes:
    """Nine levels of nine aliases each: 9^9 leaves once expanded, under a valid key."""
    rows = ["description:", "  - &a0 [x, x, x, x, x, x, x, x, x]"]
    rows += [f"  - &a{k} [" + ", ".join([f"*a{k - 1}"] * 9) + "]" for k in range(1, 9)]
    return ("\n".join(rows) + "\n").encode() + _hexagon("description: ", "name_of_it: ")


def _merge_bomb() -> bytes:
    rows = ["a: &a {x: 1, y: 2, z: 3}"]
    rows += [f"b{k}: &b{k} {{<<: [" + ", ".join([f"*{'a' if k == 0 else f'b{k - 1}'}"] * 9)
             + "]}" for k in range(9)]
    return ("\n".join(rows) + "\n").encode()


#: name -> (the file's bytes, what the CLI's error line must say after "error: FILE")
HOSTILE: dict[str, tuple[Callable[[], bytes], str]] = {
    "alias bomb": (_laughs, f":7: got a document of more than {MAX_NODES} YAML nodes once its "
                   "aliases are expanded (here *a4 expands to 66430 nodes); allowed: at most "
                   f"{MAX_NODES} nodes, an alias counting as a copy of what it refers to"),
    "merge-key bomb": (_merge_bomb, f":6: got a document of more than {MAX_NODES} YAML nodes "
                       "once its aliases are expanded (here *b3 expands to 48387 nodes)"),
    "recursive alias": (lambda: b"a: &a [*a]\n", ":1: got the alias *a inside its own anchor "
                        "&a (a recursive document); allowed: an alias of a node that is "
                        "complete where the alias appears"),
    "recursive alias in a field": (
        lambda: _hexagon("obstacles:\n  - {centre: [20.0, 0.0], size: [1.0, 4.0], name: wall}",
                         "obstacles: &o [*o]"),
        ":31: got the alias *o inside its own anchor &o (a recursive document)"),
    "nesting 10000 deep": (lambda: b"a: " + b"[" * 10_000 + b"]" * 10_000 + b"\n",
                           f":1: got collections nested more than {MAX_DEPTH} levels deep; "
                           f"allowed: at most {MAX_DEPTH} levels"),
    "block nesting 200 deep": (
        lambda: "".join(" " * k + f"k{k}:\n" for k in range(200)).encode() + b" " * 200 + b"x\n",
        f":{MAX_DEPTH}: got collections nested more than {MAX_DEPTH} levels deep"),
    "over 1 MiB": (lambda: b"description: " + b"x" * MAX_BYTES + b"\n: ][ not even YAML\n",
                   f": got more than {MAX_BYTES} bytes; allowed: a scenario of at most "
                   f"{MAX_BYTES} bytes (1 MiB)"),
    "not UTF-8": (lambda: b"name: \xff\xfe\x00binary\n", ": cannot read the file: 'utf-8' codec "
                  "can't decode byte 0xff in position 6: invalid start byte"),
    "control character": (lambda: b"name: a\x00b\n", ":1: got the control character #x0000; "
                          "allowed: printable text (YAML forbids control characters)"),
    "top-level scalar": (lambda: b"42\n", ":1: got 42; allowed: a mapping with the keys name, "
                         "description, seed, agents"),
    "top-level list": (lambda: b"- 1\n- 2\n", ":1: got [1, 2]; allowed: a mapping with the keys "
                       "name, description, seed, agents"),
    "a billion agents": (lambda: _hexagon("count: 6", "count: 1000000000"),
                         f":7: agents.count: got 1000000000; allowed: less than or equal to "
                         f"{MAX_AGENTS}"),
    "infinite gain": (lambda: _hexagon("mu3: 5.0", "mu3: .inf"),
                      ":22: gains.mu3: got inf; allowed: a finite number"),
    "1.0e+999 overflows to inf": (lambda: _hexagon("mu3: 5.0", "mu3: 1.0e+999"),
                                  ":22: gains.mu3: got inf; allowed: a finite number"),
    "1e999 overflows to inf too (YAML 1.2)": (lambda: _hexagon("mu3: 5.0", "mu3: 1e999"),
                                              ":22: gains.mu3: got inf; allowed: a finite "
                                              "number"),
    "nan gain": (lambda: _hexagon("mu4: 1.0", "mu4: .nan"),
                 ":23: gains.mu4: got nan; allowed: a finite number"),
    "duplicate key": (lambda: _hexagon("  mu4: 1.0", "  mu4: 1.0\n  mu4: 2.0"),
                      ":24: gains.mu4: duplicate key 'mu4' (first at line 23); allowed: each key "
                      "once"),
    "5000-digit integer": (lambda: _hexagon("seed: 7", "seed: " + "9" * 5000),
                           ": YAML value cannot be read: Exceeds the limit (4300 digits)"),
}


@contextlib.contextmanager
def _deadline(seconds: float) -> Iterator[None]:
    """Turn a hang into a failure (SIGALRM interrupts the parser's Python loops)."""
    def expired(signum: int, frame: object) -> None:
        raise TimeoutError(f"no answer in {seconds} s")

    old = signal.signal(signal.SIGALRM, expired)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def _validate(path: Path, capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    with _deadline(HANG):
        code = main(["validate", str(path)])
    return code, capsys.readouterr().err


@pytest.mark.parametrize("name", sorted(HOSTILE))
def test_hostile_document_exits_2_with_a_message(name, tmp_path, capsys):
    make, expected = HOSTILE[name]
    path = tmp_path / "hostile.yaml"
    path.write_bytes(make())
    code, err = _validate(path, capsys)
    assert code == ExitCode.INVALID, err
    assert err.startswith(f"error: {path}{expected}"), err
    assert "Traceback" not in err


def test_a_valid_file_still_passes(capsys):
    # negative control: the same path through the CLI accepts a good file
    code, err = _validate(DATA / "hexagon.yaml", capsys)
    assert code == ExitCode.OK and err == ""


def test_the_alias_bomb_is_refused_by_the_installed_cli(tmp_path):
    path = tmp_path / "laughs.yaml"
    path.write_bytes(_laughs())
    done = subprocess.run([sys.executable, "-m", "sim.cli", "validate", str(path)],
                          capture_output=True, text=True, timeout=HANG)
    assert done.returncode == ExitCode.INVALID
    assert "YAML nodes once its aliases are expanded" in done.stderr
