"""Run the tools on fuzz inputs, in process (the bulk) or as real processes, and judge each run.

A run is *accepted* (an exit code that means the input was taken), a clean *refusal* (the CLI's
documented refusal code with a message), a *crash* (an exception out of main, a traceback in the
output, another exit code, or a refusal without a message) or a *hang* (over ``TIMEOUT_S``).
"""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
import threading
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from importlib import import_module
from pathlib import Path

from tests.missions.fuzz.mutate import ROOT, FuzzInput

TIMEOUT_S = 10.0
_CONVERT_TO = {".plan": ".yaml", ".geojson": ".yaml", ".yaml": ".plan", ".yml": ".plan"}


@dataclass(frozen=True, slots=True, kw_only=True)
class Tool:
    name: str
    script: str  # the console script in the venv
    main: str  # module:function of the same entry, for in-process runs
    kinds: frozenset[str]
    accept: frozenset[int]
    refuse: frozenset[int]
    args: Callable[[Path, Path], list[str]]

    def entry(self) -> Callable[[list[str]], int]:
        module, func = self.main.split(":")
        return getattr(import_module(module), func)  # type: ignore[no-any-return]


def _convert_args(path: Path, out: Path) -> list[str]:
    target = out / f"converted{_CONVERT_TO.get(path.suffix, '.yaml')}"
    return ["convert", str(path), str(target)]


TOOLS: tuple[Tool, ...] = (
    # validate: 1 = problems found (missions/cli.py), 2 = unreadable input or bad arguments.
    Tool(name="missions validate", script="missions", main="missions.cli:main",
         kinds=frozenset({"mission", "scenario"}), accept=frozenset({0}),
         refuse=frozenset({1, 2}), args=lambda p, o: ["validate", str(p)]),
    # show: 1 = problems listed instead of an estimate, 2 = unreadable input.
    Tool(name="missions show", script="missions", main="missions.cli:main",
         kinds=frozenset({"mission"}), accept=frozenset({0}), refuse=frozenset({1, 2}),
         args=lambda p, o: ["show", str(p)]),
    Tool(name="missions convert", script="missions", main="missions.cli:main",
         kinds=frozenset({"mission"}), accept=frozenset({0}), refuse=frozenset({2}),
         args=_convert_args),
    # gcs plan: 3 = no feasible plan for a valid scenario (gcs/cli/__init__.py): the input was taken.
    Tool(name="gcs plan", script="gcs", main="gcs.cli:main", kinds=frozenset({"scenario"}),
         accept=frozenset({0, 3}), refuse=frozenset({2}),
         args=lambda p, o: ["plan", "--scenario", str(p), "--deadline", "0.1", "--json"]),
    Tool(name="onboard run --check --config", script="onboard", main="onboard.cli:main",
         kinds=frozenset({"agent"}), accept=frozenset({0}), refuse=frozenset({2}),
         args=lambda p, o: ["run", "--check", "--config", str(p)]),
    Tool(name="onboard run --check --scenario", script="onboard", main="onboard.cli:main",
         kinds=frozenset({"scenario"}), accept=frozenset({0}), refuse=frozenset({2}),
         args=lambda p, o: ["run", "--check", "--scenario", str(p)]),
)


def tools_for(kind: str) -> list[Tool]:
    return [t for t in TOOLS if kind in t.kinds]


@dataclass(frozen=True, slots=True, kw_only=True)
class Run:
    input: str
    tool: str
    via: str  # inprocess or subprocess
    code: int | None
    seconds: float
    verdict: str  # accepted, refused, crash, hang
    detail: str

    def to_json(self) -> dict[str, object]:
        return {"input": self.input, "tool": self.tool, "via": self.via, "code": self.code,
                "seconds": round(self.seconds, 3), "verdict": self.verdict,
                "detail": self.detail}


def _verdict(tool: Tool, code: int | None, out: str, err: str) -> tuple[str, str]:
    text = f"{err}\n{out}".strip()
    first = next((ln for ln in text.splitlines() if ln.strip()), "")[:300]
    if "Traceback (most recent call last)" in text:
        return "crash", text[-600:]
    if code in tool.accept:
        return "accepted", first
    if code in tool.refuse:
        return ("refused", first) if first else ("crash", "refused without a message")
    return "crash", f"exit code {code}: {first}"


def run_inprocess(tool: Tool, item: FuzzInput, work: Path, *, timeout_s: float = TIMEOUT_S
                  ) -> Run:
    """``tool``'s main(argv) on the input in a worker thread; over ``timeout_s`` is a hang."""
    path = item.write(work / "in")
    (work / "out").mkdir(parents=True, exist_ok=True)
    argv = tool.args(path, work / "out")
    out, err = io.StringIO(), io.StringIO()
    result: dict[str, object] = {}
    saved = sys.stdout, sys.stderr

    def target() -> None:
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                result["code"] = tool.entry()(argv)
        except BaseException:  # noqa: BLE001 - an escaped exception is what we are counting
            result["traceback"] = traceback.format_exc()

    worker = threading.Thread(target=target, name=f"fuzz {tool.name}", daemon=True)
    t0 = time.perf_counter()
    worker.start()
    worker.join(timeout_s)
    seconds = time.perf_counter() - t0
    if worker.is_alive():
        sys.stdout, sys.stderr = saved
        return Run(input=item.name, tool=tool.name, via="inprocess", code=None, seconds=seconds,
                   verdict="hang", detail=f"still running after {timeout_s:g} s")
    if "traceback" in result:
        return Run(input=item.name, tool=tool.name, via="inprocess", code=None, seconds=seconds,
                   verdict="crash", detail=str(result["traceback"])[-600:])
    code = result.get("code")
    verdict, detail = _verdict(tool, code if isinstance(code, int) else None, out.getvalue(),
                               err.getvalue())
    return Run(input=item.name, tool=tool.name, via="inprocess",
               code=code if isinstance(code, int) else None, seconds=seconds, verdict=verdict,
               detail=detail)


def script(name: str) -> list[str]:
    """The venv's console script, or the module's main run by this interpreter."""
    path = Path(sys.executable).parent / name
    if path.exists():
        return [str(path)]
    entry = next(t.main for t in TOOLS if t.script == name)
    module, func = entry.split(":")
    return [sys.executable, "-c", f"import sys; from {module} import {func}; sys.exit({func}())"]


def run_subprocess(tool: Tool, item: FuzzInput, work: Path, *, timeout_s: float = TIMEOUT_S,
                   args: list[str] | None = None) -> Run:
    """The real console script on the input, killed after ``timeout_s`` (a hang)."""
    path = item.write(work / "in")
    (work / "out").mkdir(parents=True, exist_ok=True)
    argv = [*script(tool.script), *(args if args is not None else tool.args(path, work / "out"))]
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MAVLINK20": "1", "MPLBACKEND": "Agg"}
    env = {k: v for k, v in env.items() if not k.startswith("UAV_")}
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(argv, capture_output=True, text=True, timeout=timeout_s, env=env,
                              cwd=work, stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        return Run(input=item.name, tool=tool.name, via="subprocess", code=None,
                   seconds=time.perf_counter() - t0, verdict="hang",
                   detail=f"killed after {timeout_s:g} s")
    verdict, detail = _verdict(tool, proc.returncode, proc.stdout, proc.stderr)
    return Run(input=item.name, tool=tool.name, via="subprocess", code=proc.returncode,
               seconds=time.perf_counter() - t0, verdict=verdict, detail=detail)
