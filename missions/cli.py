"""``missions``: convert, validate and show mission files (the only module here that uses rich).

Exit codes: 0 done, 1 ``validate`` (or ``show``, which then gives no estimate) found problems,
2 bad arguments or malformed input (the message names FILE:LINE, the field and the value).
"""

from __future__ import annotations

import argparse
import io
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

# Only light modules at import time: the parser is built, and --help answers, before numpy,
# yaml or the format readers load; each handler imports what it needs.
from missions.cli_common import CliParser, error_line
from missions.errors import MissionFormatError
from missions.exit_codes import ExitCode
from missions.file_formats import EXTENSIONS, Format
from missions.flavour import Flavour

if TYPE_CHECKING:
    from rich.console import Console

    from missions.formats.document import PlanDocument
    from missions.mission import GeoPoint

SCENARIO_KINDS = frozenset({"scenario", "environment"})


def _origin(text: str) -> GeoPoint:
    from missions.mission import GeoPoint

    try:
        lat, lon, alt = (float(v) for v in text.split(","))
        return GeoPoint(lat_deg=lat, lon_deg=lon, alt_amsl_m=alt)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected LAT,LON,ALT in degrees and metres AMSL ({exc})") from None


def build_parser() -> argparse.ArgumentParser:
    parser = CliParser(prog="missions", description="Mission files: convert, validate, show.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    conv = sub.add_parser("convert", help="convert between .plan, .waypoints, .yaml and .geojson",
                          description="Convert a mission file; the formats follow the extensions.")
    conv.add_argument("input", type=Path, help="the mission file to read")
    conv.add_argument("output", type=Path, help="the mission file to write (atomically)")
    _add_format(conv, "--from", "src_format", "input format (default: from the extension)")
    _add_format(conv, "--to", "dst_format", "output format (default: from the extension)")
    conv.add_argument("--origin", type=_origin, metavar="LAT,LON,ALT",
                      help="home LAT,LON,ALT(AMSL) for inputs that have none")
    _add_flavour(conv, "autopilot flavour (default: from the input, else px4)")
    conv.add_argument("--lossy", action="store_true",
                      help="allow dropping a geofence and rally points the output cannot carry")
    conv.add_argument("--allow-empty", action="store_true",
                      help="accept a mission with no items (refused by default)")
    val = sub.add_parser("validate", help="check a mission file (or a scenario)",
                         description="Check a mission file or a scenario; exit 1 on problems.")
    val.add_argument("file", help="mission file, scenario YAML or shipped scenario name")
    _add_format(val, "--from", "src_format", "input format (default: from the extension)")
    _add_flavour(val, "autopilot flavour (default: from the file, else px4)")
    val.add_argument("--allow-empty", action="store_true",
                     help="accept a mission with no items (a problem by default)")
    show = sub.add_parser("show", help="list a mission's items, distance, time and energy (or a scenario)",
                          description="List a mission's items with distance, time and energy.")
    show.add_argument("file", help="mission file, scenario YAML or shipped scenario name")
    _add_format(show, "--from", "src_format", "input format (default: from the extension)")
    _add_flavour(show, "autopilot flavour (default: from the file, else px4)")
    show.add_argument("--plot", type=Path, metavar="PNG", help="also draw the path to this PNG")
    show.add_argument("--allow-empty", action="store_true",
                      help="show a mission with no items (a problem by default)")
    return parser


def _add_format(p: argparse.ArgumentParser, flag: str, dest: str, help: str) -> None:
    p.add_argument(flag, dest=dest, choices=[f.value for f in Format], help=help)


def _add_flavour(p: argparse.ArgumentParser, help: str) -> None:
    p.add_argument("--flavour", choices=[f.value for f in Flavour], help=help)


def main(argv: list[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # argparse exits 2 on bad arguments, 0 on --help and --version
        return int(exc.code or ExitCode.OK)
    from rich.console import Console

    # Piped output would be cut at rich's default 80 columns; a mission table needs more.
    width = None if sys.stdout.isatty() else 140
    out = Console(highlight=False, width=width)
    handlers = {"convert": _convert, "validate": _validate, "show": _show}
    try:
        return handlers[args.command](args, out)
    except MissionFormatError as exc:
        _fail(args.command, str(exc))
        return ExitCode.INVALID if args.command == "validate" else ExitCode.BAD_INPUT
    except OSError as exc:
        _fail(args.command, _os_error(exc))
        return ExitCode.BAD_INPUT
    except ValueError as exc:
        _fail(args.command, str(exc))
        return ExitCode.BAD_INPUT


def _os_error(exc: OSError) -> str:
    """``FILE: reason`` (``[Errno 2] No such file or directory: 'FILE'`` reads as a crash)."""
    if exc.filename is not None and exc.strerror:
        return f"{exc.filename}: {exc.strerror.lower()}"
    return str(exc)


def _fail(command: str, message: str) -> None:
    print(error_line(f"missions {command}", message), file=sys.stderr)


def _notice(message: str) -> None:
    """What was written where: a diagnostic, so stderr (stdout keeps the data)."""
    print(message, file=sys.stderr)


def _convert(args: argparse.Namespace, out: Console) -> int:
    from missions.formats import convert_file, guess_format

    doc = convert_file(args.input, args.output, src_format=args.src_format, dst_format=args.dst_format,
                       origin=args.origin, flavour=args.flavour, lossy=args.lossy,
                       allow_empty=args.allow_empty)
    target = args.dst_format or guess_format(args.output).value
    _notice(f"wrote {args.output} ({len(doc.items)} items, {target}, {doc.flavour.value})")
    return ExitCode.OK


def _scenario_target(name: str, src_format: str | None) -> bool:
    """True when FILE names a scenario (a bare name or a kind: scenario/environment YAML file)."""
    from missions.bounded import read_bounded
    from missions.formats.yaml_mission import top_level_kind

    if src_format is not None:
        return False
    path = Path(name)
    if not path.exists():
        return path.suffix.lower() not in EXTENSIONS
    if path.suffix.lower() in (".yaml", ".yml"):
        return top_level_kind(read_bounded(path)) in SCENARIO_KINDS
    return False


def _report(name: str) -> Callable[..., Any]:
    """A scenario entry point of missions.report, imported only when needed."""
    try:
        import missions.report as report
    except ImportError as exc:
        raise ValueError(f"scenarios need missions.report, which is not available ({exc})") from None
    if not hasattr(report, name):
        raise ValueError(f"missions.report has no {name}()")
    return getattr(report, name)  # type: ignore[no-any-return]


def _validate(args: argparse.Namespace, out: Console) -> int:
    if _scenario_target(args.file, args.src_format):
        validate_scenario = _report("validate_scenario")
        found = validate_scenario(args.file)
        lines = list(found)
    else:
        from missions.formats import problems, read_file

        doc = read_file(args.file, args.src_format, args.flavour)
        lines = [str(p) for p in problems(doc, file=args.file, allow_empty=args.allow_empty)]
        if not lines:
            out.print(f"{args.file}: valid ({len(doc.items)} items)", markup=False, soft_wrap=True)
    for line in lines:
        print(line)
    return ExitCode.INVALID if lines else ExitCode.OK


def _show(args: argparse.Namespace, out: Console) -> int:
    if _scenario_target(args.file, args.src_format):
        show_scenario = _report("show_scenario")
        return int(show_scenario(args.file, plot_path=args.plot, console=out))
    from missions.formats import problems, read_file

    doc = read_file(args.file, args.src_format, args.flavour)
    out.print(_table(doc, args.file))
    found = problems(doc, file=args.file, allow_empty=args.allow_empty)
    if found:  # no estimate from numbers out of range: list what validate would
        for p in found:
            out.print(f"problem: {p}", markup=False, soft_wrap=True)
        return ExitCode.INVALID
    _print_summary(doc, out)
    if args.plot is not None:
        _plot(doc, args.plot, title=args.file)
        _notice(f"plot: {args.plot}")
    return ExitCode.OK


def _fmt(value: float) -> str:
    return "nan" if math.isnan(value) else f"{value:g}"


def _table(doc: PlanDocument, title: str) -> object:
    from rich.table import Table

    from missions.commands import GLOBAL_FRAMES, MavFrame
    from missions.formats.document import command_name

    table = Table(title=f"{title} ({doc.flavour.value}, {len(doc.items)} items)")
    for name in ("#", "command", "frame", "p1", "p2", "p3", "p4", "lat / x", "lon / y", "alt / z"):
        table.add_column(name, justify="left" if name in ("command", "frame") else "right")
    if doc.home is not None:
        h = doc.home
        table.add_row("0", "home", "GLOBAL", "", "", "", "", f"{h.lat_deg:.7f}", f"{h.lon_deg:.7f}", f"{h.alt_amsl_m:g}")
    for seq, item in enumerate(doc.items, start=1):
        try:
            frame = MavFrame(item.frame).name
        except ValueError:
            frame = str(item.frame)
        xy = (f"{item.x:.7f}", f"{item.y:.7f}") if item.frame in GLOBAL_FRAMES else (_fmt(item.x), _fmt(item.y))
        table.add_row(str(seq), command_name(item.command) or str(item.command), frame,
                      *(_fmt(p) for p in (item.param1, item.param2, item.param3, item.param4)),
                      *xy, _fmt(item.z))
    return table


def _print_summary(doc: PlanDocument, out: Console) -> None:
    from missions.formats.summary import path_length_m

    extras = []
    if doc.fence:
        extras.append(f"geofence: {len(doc.fence.polygons)} polygons, {len(doc.fence.circles)} circles")
    if doc.rally:
        extras.append(f"rally points: {len(doc.rally)}")
    if doc.complex_items:
        extras.append(f"complex items (not counted): {', '.join(c.kind for c in doc.complex_items)}")
    for line in extras:
        out.print(line, markup=False)
    try:
        from missions.report import mission_summary  # the shared performance model
    except ImportError:
        out.print(f"distance: {path_length_m(doc):.1f} m (horizontal, along positional items); "
                  "flight time and energy: estimate unavailable", markup=False)
        return
    try:
        s = mission_summary(doc.mission)
    except (ValueError, ArithmeticError) as exc:
        out.print(f"distance: {path_length_m(doc):.1f} m; estimate unavailable ({exc})", markup=False)
        return
    out.print(f"distance: {s.distance_m:.1f} m, estimated flight time {s.time_s:.0f} s, "
              f"energy {s.energy_wh:.1f} Wh", markup=False)


def _plot(doc: PlanDocument, path: Path, *, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from missions.formats.atomic import write_atomic
    from missions.formats.summary import path_points

    fig, ax = plt.subplots(figsize=(7, 6))
    try:
        pts = path_points(doc)
        if pts:
            ax.plot([p[1] for p in pts], [p[0] for p in pts], "-o", ms=3, lw=1.2, label="path")
            _travel_arrows(ax, pts)
        if doc.home is not None:
            ax.plot(doc.home.lon_deg, doc.home.lat_deg, "k^", ms=9, label="home")
        labelled: set[str] = set()

        def once(label: str) -> str:
            """A legend entry for the first mark of each kind only."""
            if label in labelled:
                return "_nolegend_"
            labelled.add(label)
            return label

        for poly in doc.fence.polygons:
            ring = [*poly.vertices_deg, *poly.vertices_deg[:1]]
            kind = "inclusion fence" if poly.inclusion else "exclusion fence"
            ax.plot([v[1] for v in ring], [v[0] for v in ring], "g-" if poly.inclusion else "r-",
                    lw=1, label=once(kind))
        for c in doc.fence.circles:
            # A circle of radius_m drawn in degrees: an ellipse once longitude shrinks with latitude.
            t = [2 * math.pi * k / 72 for k in range(73)]
            dlat = c.radius_m / 111_320.0
            dlon = dlat / max(math.cos(math.radians(c.lat_deg)), 1e-6)
            kind = "inclusion fence" if c.inclusion else "exclusion fence"
            ax.plot([c.lon_deg + dlon * math.cos(a) for a in t],
                    [c.lat_deg + dlat * math.sin(a) for a in t],
                    "g-" if c.inclusion else "r-", lw=1, label=once(kind))
        for r in doc.rally:
            ax.plot(r.lon_deg, r.lat_deg, "m*", ms=8, label=once("rally point"))
        if pts:
            ax.set_aspect(1.0 / max(math.cos(math.radians(pts[0][0])), 1e-6))
        ax.set_xlabel("longitude [deg]")
        ax.set_ylabel("latitude [deg]")
        ax.set_title(title)
        ax.legend(loc="best")
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=110)
    finally:
        plt.close(fig)
    write_atomic(path, buf.getvalue())


def _travel_arrows(ax: object, pts: list[tuple[float, float]]) -> None:
    """An arrow at the middle of each leg, pointing the way the vehicle flies it."""
    for (lat0, lon0), (lat1, lon1) in zip(pts, pts[1:]):
        if (lat0, lon0) == (lat1, lon1):
            continue
        mid_lon, mid_lat = (lon0 + lon1) / 2, (lat0 + lat1) / 2
        ax.annotate("", xy=(mid_lon + (lon1 - lon0) * 0.05, mid_lat + (lat1 - lat0) * 0.05),  # type: ignore[attr-defined]
                    xytext=(mid_lon, mid_lat),
                    arrowprops={"arrowstyle": "->", "color": "C0", "lw": 1.2})


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
