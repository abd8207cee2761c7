"""Regenerate ``uav_replan_dialect.py`` from ``uav_replan.xml`` with pymavlink's mavgen.

mavgen resolves ``<include>common.xml</include>`` relative to the including file, and pymavlink
wheels ship common.xml (with standard.xml and minimal.xml) under ``pymavlink/dialects/v20`` rather
than a ``message_definitions`` tree. So the dialect XML is copied next to pymavlink's own XML in a
scratch directory and generated there; no copy of common.xml is kept in this repository.

Run: ``python -m missions.mavlink.regenerate`` (writes the committed module) or pass an output path.
"""

from __future__ import annotations

import contextlib
import io
import shutil
import tempfile
from pathlib import Path

import pymavlink
from pymavlink.generator import mavgen

HERE = Path(__file__).resolve().parent
DIALECT_XML = HERE / "uav_replan.xml"
DIALECT_MODULE = HERE / "uav_replan_dialect.py"


def pymavlink_xml_dir() -> Path:
    """The directory holding the common.xml that this pymavlink's own modules were built from."""
    root = Path(pymavlink.__file__).resolve().parent
    for candidate in (root / "dialects" / "v20", root.parent / "message_definitions" / "v1.0"):
        if (candidate / "common.xml").is_file():
            return candidate
    raise FileNotFoundError(f"no common.xml under {root}: is pymavlink installed with its XML?")


def generate(output: Path, *, xml: Path = DIALECT_XML) -> Path:
    """Write the Python 3, MAVLink 2 module for ``xml`` to ``output`` and return its path."""
    output = output.resolve()
    output.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="uav_replan_mavgen_") as scratch:
        work = Path(scratch)
        for included in pymavlink_xml_dir().glob("*.xml"):
            shutil.copyfile(included, work / included.name)
        shutil.copyfile(xml, work / xml.name)
        opts = mavgen.Opts(str(output), wire_protocol="2.0", language="Python3", validate=True)
        log = io.StringIO()
        # mavgen reports progress and errors on stdout; keep it for the error message only.
        with contextlib.redirect_stdout(log):
            ok = mavgen.mavgen(opts, [str(work / xml.name)])
        if not ok:
            raise RuntimeError(f"mavgen failed on {xml}:\n{log.getvalue()}")
    return output


def main(argv: list[str] | None = None) -> int:
    from missions.cli_common import CliParser
    from missions.exit_codes import ExitCode

    parser = CliParser(prog="python -m missions.mavlink.regenerate",
                       description="Regenerate the dialect module from uav_replan.xml.")
    parser.add_argument("output", nargs="?", type=Path, default=DIALECT_MODULE,
                        help=f"the module to write (default: the committed {DIALECT_MODULE.name})")
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse exits 2 on bad arguments, 0 on --help and --version
        return int(exc.code or ExitCode.OK)
    print(generate(args.output))
    return ExitCode.OK


if __name__ == "__main__":
    raise SystemExit(main())
