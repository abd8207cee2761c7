"""Seeded mutations of every field of the shipped inputs, for the input fuzzing.

Seeds: the default scenario and the urban environment it flies in (missions/data), the sample
.plan and YAML mission (tests/data/missions), the .geojson the sample .plan converts to, and an
agent config holding every setting (seeds/agent.yaml). A *field* is a schema key: the path to a
value with list indices generalised (``waypoints[*].east_m``); each mutation puts one hostile
literal at one concrete path of that field (or deletes it) and writes the document back as text,
so literals no serializer would write (a 5,001-digit integer, 10,000 brackets) reach the parser.
"""

from __future__ import annotations

import copy
import functools
import json
import os
import random
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[3]
SEEDS = Path(__file__).resolve().parent / "seeds"
CORPUS = Path(__file__).resolve().parent / "corpus"
SCENARIO = ROOT / "missions" / "data" / "scenarios" / "default.yaml"
ENVIRONMENT = ROOT / "missions" / "data" / "environments" / "urban.yaml"
SAMPLES = ROOT / "tests" / "data" / "missions"
_MARK = "__FUZZ_VALUE__"
_YamlLoader: type = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
_YamlDumper: type = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
DELETE = "<delete>"

# name -> (JSON literal, YAML literal); None: that syntax has no such literal.
HOSTILE: dict[str, tuple[str | None, str | None]] = {
    "int30": ("9" * 30, "9" * 30),  # the largest integer the bounds admit
    "int31": ("1" + "0" * 30, "1" + "0" * 30),
    "int401": ("1" + "0" * 400, "1" + "0" * 400),
    "int5001": ("1" + "0" * 5000, "1" + "0" * 5000),
    "float1e308": ("1e308", "1.0e+308"),
    "float-1e308": ("-1e308", "-1.0e+308"),
    "float1e12": ("1e12", "1e12"),
    "float1e400": ("1e400", "1.0e+400"),
    "negative": ("-1", "-1"),
    "zero": ("0", "0"),
    "tiny": ("5e-324", "5.0e-324"),
    "nan": ("NaN", ".nan"),
    "inf": ("Infinity", ".inf"),
    "null": ("null", "~"),
    "true": ("true", "true"),
    "string": ('"x"', "x"),
    "devzero": ('"/dev/zero"', "/dev/zero"),
    "empty_list": ("[]", "[]"),
    "empty_map": ("{}", "{}"),
    "list_of_nulls": ("[null, null, null, null, null, null, null]", "[~, ~, ~, ~, ~, ~, ~]"),
    "deep10000": ("[" * 10_000 + "]" * 10_000, "[" * 10_000 + "]" * 10_000),
    "deep65": ("[" * 65 + "]" * 65, "[" * 65 + "]" * 65),
    "binary": (None, "!!binary eA=="),
    "timestamp": (None, "2001-12-14t21:59:43.10-05:00"),
    "sexagesimal": (None, "1" + ":59" * 40),
    DELETE: ("", ""),
}


@dataclass(frozen=True, slots=True, kw_only=True)
class Seed:
    name: str  # scenario, environment, plan, geojson, mission_yaml, agent
    kind: str  # what the tools treat it as: scenario, mission or agent
    syntax: str  # json or yaml
    filename: str  # the name the mutated main file is written under
    text: str


@dataclass(frozen=True, slots=True, kw_only=True)
class FuzzInput:
    """One input: the files to write (the main one first) and what kind of input it is."""

    name: str
    kind: str
    files: tuple[tuple[str, bytes], ...] = ()
    source: Path | None = None  # a committed file, read where it is

    def write(self, directory: Path) -> Path:
        """The path of the main file: the committed one, or the files written to ``directory``."""
        if self.source is not None:
            return self.source
        directory.mkdir(parents=True, exist_ok=True)
        for name, data in self.files:
            (directory / name).write_bytes(data)
        return directory / self.files[0][0]


def _scenario_text(environment: str) -> str:
    text = SCENARIO.read_text(encoding="utf-8")
    return text.replace("environment: ../environments/urban.yaml", f"environment: {environment}")


@functools.cache
def seeds() -> tuple[Seed, ...]:
    from missions.formats import Format, dumps, loads

    plan = (SAMPLES / "sample.plan").read_text(encoding="utf-8")
    geojson = dumps(loads(plan, Format.PLAN, file="sample.plan"), Format.GEOJSON)
    return (
        Seed(name="scenario", kind="scenario", syntax="yaml", filename="scenario.yaml",
             text=_scenario_text("urban.yaml")),
        Seed(name="environment", kind="scenario", syntax="yaml", filename="urban.yaml",
             text=ENVIRONMENT.read_text(encoding="utf-8")),
        Seed(name="plan", kind="mission", syntax="json", filename="input.plan", text=plan),
        Seed(name="geojson", kind="mission", syntax="json", filename="input.geojson",
             text=geojson),
        Seed(name="mission_yaml", kind="mission", syntax="yaml", filename="input.yaml",
             text=(SAMPLES / "sample.yaml").read_text(encoding="utf-8")),
        Seed(name="agent", kind="agent", syntax="yaml", filename="agent.yaml",
             text=(SEEDS / "agent.yaml").read_text(encoding="utf-8")),
    )


Path_ = tuple[str | int, ...]


def _paths(node: object, prefix: Path_ = ()) -> Iterator[Path_]:
    if isinstance(node, dict):
        for key, value in node.items():
            yield (*prefix, key)
            yield from _paths(value, (*prefix, key))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            yield (*prefix, i)
            yield from _paths(value, (*prefix, i))


def field_of(path: Path_) -> str:
    out = ""
    for step in path:
        out += "[*]" if isinstance(step, int) else (f".{step}" if out else str(step))
    return out


def fields(seed: Seed) -> dict[str, list[Path_]]:
    """Every field of a seed with the concrete paths that hold it."""
    out: dict[str, list[Path_]] = {}
    for path in _paths(_parse(seed)):
        out.setdefault(field_of(path), []).append(path)
    return out


@functools.lru_cache(maxsize=16)
def _parsed(seed: Seed) -> object:
    if seed.syntax == "json":
        return json.loads(seed.text)
    return yaml.load(seed.text, Loader=_YamlLoader)  # noqa: S506 - a safe loader


def _parse(seed: Seed) -> object:
    return copy.deepcopy(_parsed(seed))


def mutate(seed: Seed, path: Path_, hostile: str) -> str | None:
    """The seed's text with ``hostile`` at ``path``; None when the syntax has no such literal."""
    literal = HOSTILE[hostile][0 if seed.syntax == "json" else 1]
    if literal is None:
        return None
    root = _parse(seed)
    node = root
    for step in path[:-1]:
        node = node[step]  # type: ignore[index]
    if hostile == DELETE:
        del node[path[-1]]  # type: ignore[attr-defined]
        return _dump(seed, root)
    node[path[-1]] = _MARK  # type: ignore[index]
    text = _dump(seed, root)
    mark = json.dumps(_MARK) if seed.syntax == "json" else _MARK
    return text.replace(mark, literal, 1)


def _dump(seed: Seed, root: object) -> str:
    if seed.syntax == "json":
        return json.dumps(root, indent=1)
    return yaml.dump(root, Dumper=_YamlDumper, sort_keys=False, default_flow_style=None,
                     width=10_000)


def _files(seed: Seed, text: str) -> tuple[tuple[str, bytes], ...]:
    main = (seed.filename, text.encode("utf-8"))
    if seed.name == "scenario":
        return (main, ("urban.yaml", ENVIRONMENT.read_bytes()))
    if seed.name == "environment":
        return (("scenario.yaml", _scenario_text("urban.yaml").encode()), main)
    return (main,)


def generate(*, seed: int, per_field: int | None = 1, names: tuple[str, ...] | None = None
             ) -> Iterator[FuzzInput]:
    """Mutations of every field of every seed: ``per_field`` hostile values drawn for each field
    (None: all of them), each at one concrete path drawn from the field's paths."""
    rng = random.Random(seed)
    for s in seeds():
        if names is not None and s.name not in names:
            continue
        for field, paths in fields(s).items():
            kinds = [h for h in HOSTILE if HOSTILE[h][0 if s.syntax == "json" else 1] is not None]
            chosen = kinds if per_field is None else rng.sample(kinds, min(per_field, len(kinds)))
            for hostile in chosen:
                path = rng.choice(paths)
                text = mutate(s, path, hostile)
                if text is not None:
                    yield FuzzInput(name=f"{s.name}:{field}={hostile}", kind=s.kind,
                                    files=_files(s, text))


def corpus() -> list[FuzzInput]:
    """The committed inputs, one per failure seen on the tools before they were bounded."""
    out = []
    for path in sorted(p for p in CORPUS.iterdir() if p.is_file() and p.name != "README.md"):
        kind = ("agent" if path.name.startswith("agent_") else
                "scenario" if path.name.startswith("scenario_") else "mission")
        out.append(FuzzInput(name=f"corpus:{path.name}", kind=kind, source=path))
    return out


def special_inputs(directory: Path) -> list[FuzzInput]:
    """Files no text mutation makes: past the size bound (sparse), devices, FIFOs, a directory."""
    directory.mkdir(parents=True, exist_ok=True)
    out = []
    for name, kind in (("big.plan", "mission"), ("big_scenario.yaml", "scenario"),
                       ("big_agent.yaml", "agent")):
        with (directory / name).open("wb") as fh:
            fh.truncate(17 * 1024 * 1024)
        out.append(FuzzInput(name=f"special:{name} (17 MiB)", kind=kind, source=directory / name))
    for name, kind in (("fifo.plan", "mission"), ("fifo_scenario.yaml", "scenario"),
                       ("fifo_agent.yaml", "agent")):
        os.mkfifo(directory / name)
        out.append(FuzzInput(name=f"special:{name} (FIFO)", kind=kind, source=directory / name))
    (directory / "dir.plan").mkdir()
    out.append(FuzzInput(name="special:dir.plan (directory)", kind="mission",
                         source=directory / "dir.plan"))
    out.append(FuzzInput(name="special:/dev/zero (agent config)", kind="agent",
                         source=Path("/dev/zero")))
    return out
